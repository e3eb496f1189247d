#include "slSparseImage.h"

#include <algorithm>
#include <cstring>

namespace sortlast
{

PixelRect UnionRect(const PixelRect& a, const PixelRect& b)
{
  if (a.Empty())
  {
    return b;
  }
  if (b.Empty())
  {
    return a;
  }
  PixelRect r;
  r.X0 = std::min(a.X0, b.X0);
  r.Y0 = std::min(a.Y0, b.Y0);
  r.X1 = std::max(a.X1, b.X1);
  r.Y1 = std::max(a.Y1, b.Y1);
  return r;
}

PixelRect ActiveRect(const PixelKey* keys, int w, int h)
{
  PixelRect r;
  r.X0 = w;
  r.Y0 = h;
  for (int y = 0; y < h; ++y)
  {
    const PixelKey* row = keys + static_cast<std::size_t>(y) * static_cast<std::size_t>(w);
    int first = 0;
    while (first < w && row[first] == BackgroundKey)
    {
      ++first;
    }
    if (first == w)
    {
      continue;
    }
    int last = w - 1;
    while (row[last] == BackgroundKey)
    {
      --last;
    }
    r.X0 = std::min(r.X0, first);
    r.X1 = std::max(r.X1, last + 1);
    r.Y0 = std::min(r.Y0, y);
    r.Y1 = y + 1;
  }
  if (r.Empty())
  {
    r = PixelRect();
  }
  return r;
}

namespace
{

struct RunBuilder
{
  std::vector<std::uint32_t>& Runs;
  PixelKey* Active;
  std::size_t NumberOfActive = 0;
  std::uint32_t I = 0;
  std::uint32_t A = 0;

  void Inactive(std::size_t k)
  {
    if (this->A)
    {
      this->Runs.push_back(this->I);
      this->Runs.push_back(this->A);
      this->I = 0;
      this->A = 0;
    }
    this->I += static_cast<std::uint32_t>(k);
  }

  void Scan(const PixelKey* p, std::size_t n)
  {
    std::size_t i = 0;
    while (i < n)
    {
      std::size_t j = i;
      while (j < n && p[j] == BackgroundKey)
      {
        ++j;
      }
      if (j > i)
      {
        this->Inactive(j - i);
      }
      i = j;
      PixelKey* out = this->Active + this->NumberOfActive;
      while (j < n && p[j] != BackgroundKey)
      {
        *out++ = p[j];
        ++j;
      }
      this->NumberOfActive += j - i;
      this->A += static_cast<std::uint32_t>(j - i);
      i = j;
    }
  }

  void Finish()
  {
    if (this->I || this->A)
    {
      this->Runs.push_back(this->I);
      this->Runs.push_back(this->A);
    }
  }
};

void WriteHeader(PixelKey* out, const SparseHeader& h)
{
  std::memcpy(out, &h, sizeof(h));
}

} // namespace

std::size_t EncodeSparse(const PixelKey* keys, int width, std::size_t begin, std::size_t end,
  const PixelRect& rect, std::vector<PixelKey>& out, std::vector<std::uint32_t>& scratchRuns)
{
  const std::size_t n = end > begin ? end - begin : 0;
  const std::size_t words = SparseBound(n) / 8;
  if (out.size() < words)
  {
    out.resize(words);
  }
  scratchRuns.clear();
  RunBuilder b{ scratchRuns, out.data() + 4 };
  const std::size_t w = static_cast<std::size_t>(width > 0 ? width : 1);
  if (n > 0)
  {
    if (rect.Empty())
    {
      b.Inactive(n);
    }
    else
    {
      const std::size_t x0 = static_cast<std::size_t>(std::max(rect.X0, 0));
      const std::size_t x1 = std::min(static_cast<std::size_t>(std::max(rect.X1, 0)), w);
      const std::size_t y0 = static_cast<std::size_t>(std::max(rect.Y0, 0));
      const std::size_t y1 = static_cast<std::size_t>(std::max(rect.Y1, 0));
      // Rows before the rectangle in one go.
      std::size_t p = begin;
      const std::size_t rectStart = std::min(std::max(y0 * w, begin), end);
      if (rectStart > p)
      {
        b.Inactive(rectStart - p);
        p = rectStart;
      }
      const std::size_t rectEnd = std::max(std::min(y1 * w, end), p);
      while (p < rectEnd)
      {
        const std::size_t y = p / w;
        const std::size_t rowStart = y * w;
        const std::size_t segEnd = std::min(rowStart + w, rectEnd);
        const std::size_t a = std::min(std::max(rowStart + x0, p), segEnd);
        const std::size_t c = std::max(std::min(rowStart + x1, segEnd), a);
        if (a > p)
        {
          b.Inactive(a - p);
        }
        if (c > a)
        {
          b.Scan(keys + a, c - a);
        }
        if (segEnd > c)
        {
          b.Inactive(segEnd - c);
        }
        p = segEnd;
      }
      if (end > p)
      {
        b.Inactive(end - p);
      }
    }
  }
  b.Finish();

  SparseHeader h;
  h.Pixels = static_cast<std::uint32_t>(n);
  h.X0 = rect.X0;
  h.Y0 = rect.Y0;
  h.X1 = rect.X1;
  h.Y1 = rect.Y1;
  const std::size_t pairs = scratchRuns.size() / 2;
  if (b.NumberOfActive + pairs > n)
  {
    h.Format = SparseHeader::Raw;
    h.Runs = 0;
    h.Active = static_cast<std::uint32_t>(n);
    WriteHeader(out.data(), h);
    if (n)
    {
      std::memcpy(out.data() + 4, keys + begin, 8 * n);
    }
    return SparseBound(n);
  }
  h.Format = SparseHeader::Sparse;
  h.Runs = static_cast<std::uint32_t>(pairs);
  h.Active = static_cast<std::uint32_t>(b.NumberOfActive);
  WriteHeader(out.data(), h);
  if (pairs)
  {
    std::memcpy(out.data() + 4 + b.NumberOfActive, scratchRuns.data(), 8 * pairs);
  }
  return sizeof(SparseHeader) + 8 * (b.NumberOfActive + pairs);
}

namespace
{

template <bool Merge>
bool Decode(const void* data, std::size_t bytes, PixelKey* dst, std::size_t pixels, PixelRect* rect)
{
  if (bytes < sizeof(SparseHeader))
  {
    return false;
  }
  SparseHeader h;
  std::memcpy(&h, data, sizeof(h));
  if (h.Pixels != pixels)
  {
    return false;
  }
  const PixelKey* keys = static_cast<const PixelKey*>(data) + 4;
  if (h.Format == SparseHeader::Raw)
  {
    if (bytes != SparseBound(pixels))
    {
      return false;
    }
    if (Merge)
    {
      MergeKeys(dst, keys, pixels);
    }
    else if (pixels)
    {
      std::memcpy(dst, keys, 8 * pixels);
    }
  }
  else if (h.Format == SparseHeader::Sparse)
  {
    if (bytes != sizeof(SparseHeader) + 8 * (static_cast<std::size_t>(h.Active) + h.Runs))
    {
      return false;
    }
    const unsigned char* runs =
      static_cast<const unsigned char*>(data) + sizeof(SparseHeader) + 8 * std::size_t(h.Active);
    std::size_t pos = 0;
    std::size_t used = 0;
    for (std::uint32_t r = 0; r < h.Runs; ++r)
    {
      std::uint32_t ia[2];
      std::memcpy(ia, runs + 8 * std::size_t(r), 8);
      if (ia[0] > pixels - pos || ia[1] > pixels - pos - ia[0] || ia[1] > h.Active - used)
      {
        return false;
      }
      if (!Merge)
      {
        std::fill(dst + pos, dst + pos + ia[0], BackgroundKey);
      }
      pos += ia[0];
      if (Merge)
      {
        MergeKeys(dst + pos, keys + used, ia[1]);
      }
      else
      {
        std::memcpy(dst + pos, keys + used, 8 * std::size_t(ia[1]));
      }
      pos += ia[1];
      used += ia[1];
    }
    if (pos != pixels || used != h.Active)
    {
      return false;
    }
  }
  else
  {
    return false;
  }
  if (rect)
  {
    rect->X0 = h.X0;
    rect->Y0 = h.Y0;
    rect->X1 = h.X1;
    rect->Y1 = h.Y1;
  }
  return true;
}

} // namespace

bool MergeSparse(const void* data, std::size_t bytes, PixelKey* dst, std::size_t pixels, PixelRect* rect)
{
  return Decode<true>(data, bytes, dst, pixels, rect);
}

bool CopySparse(const void* data, std::size_t bytes, PixelKey* dst, std::size_t pixels, PixelRect* rect)
{
  return Decode<false>(data, bytes, dst, pixels, rect);
}

} // namespace sortlast

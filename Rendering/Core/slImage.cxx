#include "slImage.h"

#include <algorithm>
#include <cstring>

namespace sortlast
{

void ImageRGBAZ::Resize(int w, int h)
{
  this->Width = std::max(0, w);
  this->Height = std::max(0, h);
  this->Color.resize(4 * this->NumberOfPixels());
  this->Depth.resize(this->NumberOfPixels());
  this->Bounds = ImageBounds();
}

void ImageRGBAZ::Clear(const std::uint8_t rgba[4], float depth)
{
  const std::size_t n = this->NumberOfPixels();
  std::uint8_t* c = this->Color.data();
  for (std::size_t i = 0; i < n; ++i)
  {
    c[4 * i + 0] = rgba[0];
    c[4 * i + 1] = rgba[1];
    c[4 * i + 2] = rgba[2];
    c[4 * i + 3] = rgba[3];
  }
  std::fill(this->Depth.begin(), this->Depth.end(), depth);
  this->Bounds = ImageBounds();
}

void ImageRGBAZ::ComputeBounds(const std::uint8_t clear[4])
{
  this->Bounds = ImageBounds();
  const std::size_t n = this->NumberOfPixels();
  if (this->Color.size() != 4 * n || this->Depth.size() != n)
  {
    return;
  }
  ImageBounds b;
  b.X0 = this->Width;
  b.Y0 = this->Height;
  std::memcpy(b.ClearColor, clear, 4);
  std::uint32_t c;
  std::memcpy(&c, clear, 4);
  for (int y = 0; y < this->Height; ++y)
  {
    for (int x = 0; x < this->Width; ++x)
    {
      const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(this->Width) + x;
      std::int32_t z;
      std::uint32_t rgba;
      std::memcpy(&z, &this->Depth[i], 4);
      std::memcpy(&rgba, &this->Color[4 * i], 4);
      if (z < 0x3f800000) // active (sorts below 1.0f)
      {
        b.X0 = std::min(b.X0, x);
        b.X1 = std::max(b.X1, x + 1);
        b.Y0 = std::min(b.Y0, y);
        b.Y1 = std::max(b.Y1, y + 1);
      }
      else if (z != 0x3f800000 || rgba != c)
      {
        return; // an inactive pixel that is not the clear value: no hint
      }
    }
  }
  if (b.X0 >= b.X1 || b.Y0 >= b.Y1)
  {
    b.X0 = b.Y0 = b.X1 = b.Y1 = 0;
  }
  b.Known = true;
  b.InsideCanonical = true;
  this->Bounds = b;
}

void ImageRGBAZ::FillOutsideBounds()
{
  const std::size_t n = this->NumberOfPixels();
  if (!this->Bounds.Known || this->Color.size() != 4 * n || this->Depth.size() != n)
  {
    return;
  }
  const int x0 = std::min(std::max(this->Bounds.X0, 0), this->Width);
  const int x1 = std::min(std::max(this->Bounds.X1, x0), this->Width);
  const int y0 = std::min(std::max(this->Bounds.Y0, 0), this->Height);
  const int y1 = std::min(std::max(this->Bounds.Y1, y0), this->Height);
  const bool empty = x0 >= x1 || y0 >= y1;
  const std::size_t w = static_cast<std::size_t>(this->Width);
  auto fill = [this](std::size_t a, std::size_t b) {
    for (std::size_t i = a; i < b; ++i)
    {
      std::memcpy(&this->Color[4 * i], this->Bounds.ClearColor, 4);
      this->Depth[i] = 1.0f;
    }
  };
  for (int y = 0; y < this->Height; ++y)
  {
    const std::size_t row = static_cast<std::size_t>(y) * w;
    if (empty || y < y0 || y >= y1)
    {
      fill(row, row + w);
    }
    else
    {
      fill(row, row + static_cast<std::size_t>(x0));
      fill(row + static_cast<std::size_t>(x1), row + w);
    }
  }
  this->Bounds.OutsideImplied = false;
}

std::size_t ImageRGBAZ::CountActivePixels() const
{
  return static_cast<std::size_t>(
    std::count_if(this->Depth.begin(), this->Depth.end(), [](float z) { return z < 1.0f; }));
}

} // namespace sortlast

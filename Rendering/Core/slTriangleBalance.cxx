#include "slTriangleBalance.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>

namespace sortlast
{
namespace
{
// Tags of the balancing messages (the compositors use 0..15).
enum : int
{
  TagCount = 32,
  TagCounts = 33,
  TagSize = 34,
  TagData = 35
};

template <typename T>
void Put(std::vector<std::uint8_t>& buf, const T* data, std::size_t n)
{
  const std::size_t at = buf.size();
  buf.resize(at + n * sizeof(T));
  if (n)
  {
    std::memcpy(buf.data() + at, data, n * sizeof(T));
  }
}

template <typename T>
bool Get(const std::vector<std::uint8_t>& buf, std::size_t& at, T* data, std::size_t n)
{
  if (at + n * sizeof(T) > buf.size())
  {
    return false;
  }
  if (n)
  {
    std::memcpy(data, buf.data() + at, n * sizeof(T));
  }
  at += n * sizeof(T);
  return true;
}

std::vector<std::uint8_t> Serialize(const TriangleSoup& s)
{
  std::vector<std::uint8_t> buf;
  const std::uint64_t header[2] = { s.Materials.size(), s.Size() };
  Put(buf, header, 2);
  Put(buf, s.Materials.data(), s.Materials.size());
  Put(buf, s.Points.data(), s.Points.size());
  Put(buf, s.Normals.data(), s.Normals.size());
  Put(buf, s.Colors.data(), s.Colors.size());
  Put(buf, s.Material.data(), s.Material.size());
  return buf;
}

bool Deserialize(const std::vector<std::uint8_t>& buf, TriangleSoup& s)
{
  s.Clear();
  if (buf.empty())
  {
    return true;
  }
  std::size_t at = 0;
  std::uint64_t header[2];
  if (!Get(buf, at, header, 2))
  {
    return false;
  }
  const std::size_t n = header[1];
  s.Materials.resize(header[0]);
  s.Points.resize(9 * n);
  s.Normals.resize(9 * n);
  s.Colors.resize(12 * n);
  s.Material.resize(n);
  bool ok = Get(buf, at, s.Materials.data(), s.Materials.size()) &&
    Get(buf, at, s.Points.data(), s.Points.size()) &&
    Get(buf, at, s.Normals.data(), s.Normals.size()) &&
    Get(buf, at, s.Colors.data(), s.Colors.size()) &&
    Get(buf, at, s.Material.data(), s.Material.size()) && at == buf.size();
  for (std::uint32_t m : s.Material)
  {
    ok = ok && m < s.Materials.size();
  }
  return ok;
}

// 3x3 cofactor matrix of the upper-left of a row-major 4x4: proportional to
// the inverse transpose, which carries normals. Sign kept so mirrored
// matrices keep outward normals.
void NormalMatrix(const double m[16], double n[9])
{
  const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9],
               i = m[10];
  n[0] = e * i - f * h;
  n[1] = -(d * i - f * g);
  n[2] = d * h - e * g;
  n[3] = -(b * i - c * h);
  n[4] = a * i - c * g;
  n[5] = -(a * h - b * g);
  n[6] = b * f - c * e;
  n[7] = -(a * f - c * d);
  n[8] = a * e - b * d;
  const double det = a * n[0] + b * n[1] + c * n[2];
  if (det < 0)
  {
    for (int k = 0; k < 9; ++k)
    {
      n[k] = -n[k];
    }
  }
}
}

void TriangleSoup::Clear()
{
  this->Points.clear();
  this->Normals.clear();
  this->Colors.clear();
  this->Material.clear();
  this->Materials.clear();
}

void TriangleSoup::Append(const TriangleSoup& o, std::size_t first, std::size_t count)
{
  count = std::min(count, o.Size() > first ? o.Size() - first : 0);
  std::map<std::uint32_t, std::uint32_t> remap;
  for (std::size_t t = first; t < first + count; ++t)
  {
    auto it = remap.find(o.Material[t]);
    if (it == remap.end())
    {
      it = remap.emplace(o.Material[t], static_cast<std::uint32_t>(this->Materials.size())).first;
      this->Materials.push_back(o.Materials[o.Material[t]]);
    }
    this->Material.push_back(it->second);
  }
  this->Points.insert(this->Points.end(), o.Points.begin() + 9 * first,
    o.Points.begin() + 9 * (first + count));
  this->Normals.insert(this->Normals.end(), o.Normals.begin() + 9 * first,
    o.Normals.begin() + 9 * (first + count));
  this->Colors.insert(this->Colors.end(), o.Colors.begin() + 12 * first,
    o.Colors.begin() + 12 * (first + count));
}

TriangleSoup FlattenScene(const RasterScene& scene)
{
  TriangleSoup soup;
  for (const RasterMesh& mesh : scene.Meshes)
  {
    if (!mesh.Triangles || (!mesh.PointsFloat && !mesh.PointsDouble))
    {
      continue;
    }
    SoupMaterial mat;
    mat.Material = mesh.Material;
    std::copy(mesh.Color, mesh.Color + 4, mat.Color);
    mat.HasNormals = mesh.Normals != nullptr;
    mat.HasColors = mesh.Colors != nullptr;
    mat.BackfaceCulling = mesh.BackfaceCulling;
    mat.FrontfaceCulling = mesh.FrontfaceCulling;
    mat.Lighting = mesh.Lighting;
    const auto materialId = static_cast<std::uint32_t>(soup.Materials.size());
    soup.Materials.push_back(mat);

    const double* M = mesh.Matrix;
    double N[9];
    NormalMatrix(M, N);
    for (std::size_t t = 0; t < mesh.NumberOfTriangles; ++t)
    {
      const std::uint32_t* tri = mesh.Triangles + 3 * t;
      if (tri[0] >= mesh.NumberOfPoints || tri[1] >= mesh.NumberOfPoints ||
        tri[2] >= mesh.NumberOfPoints)
      {
        continue;
      }
      for (int v = 0; v < 3; ++v)
      {
        const std::size_t i = tri[v];
        double p[3];
        for (int k = 0; k < 3; ++k)
        {
          p[k] = mesh.PointsDouble ? mesh.PointsDouble[3 * i + k] : mesh.PointsFloat[3 * i + k];
        }
        const double w = M[12] * p[0] + M[13] * p[1] + M[14] * p[2] + M[15];
        for (int r = 0; r < 3; ++r)
        {
          const double x = M[4 * r] * p[0] + M[4 * r + 1] * p[1] + M[4 * r + 2] * p[2] + M[4 * r + 3];
          soup.Points.push_back(w != 0 && w != 1 ? x / w : x);
        }
        for (int r = 0; r < 3; ++r)
        {
          double n = 0;
          if (mesh.Normals)
          {
            const float* q = mesh.Normals + 3 * i;
            n = N[3 * r] * q[0] + N[3 * r + 1] * q[1] + N[3 * r + 2] * q[2];
          }
          soup.Normals.push_back(static_cast<float>(n));
        }
        const std::uint8_t* c = mesh.Colors ? mesh.Colors + 4 * i : mesh.Color;
        soup.Colors.insert(soup.Colors.end(), c, c + 4);
      }
      soup.Material.push_back(materialId);
    }
  }
  return soup;
}

BalancePlan PlanBalance(const std::vector<std::uint64_t>& counts, int rank)
{
  BalancePlan plan;
  const int P = static_cast<int>(counts.size());
  if (rank < 0 || rank >= P)
  {
    return plan;
  }
  std::vector<std::uint64_t> prefix(P + 1, 0);
  for (int r = 0; r < P; ++r)
  {
    prefix[r + 1] = prefix[r] + counts[r];
  }
  const std::uint64_t T = prefix[P];
  plan.Total = T;
  // Target range of rank q: [T*q/P, T*(q+1)/P), in 128 bits so no overflow.
  auto target = [T, P](int q) {
    return static_cast<std::uint64_t>(static_cast<unsigned __int128>(T) * q / P);
  };
  auto overlap = [](std::uint64_t a0, std::uint64_t a1, std::uint64_t b0, std::uint64_t b1) {
    const std::uint64_t lo = std::max(a0, b0), hi = std::min(a1, b1);
    return std::make_pair(lo, hi > lo ? hi - lo : 0);
  };
  const std::uint64_t mine0 = prefix[rank], mine1 = prefix[rank + 1];
  for (int q = 0; q < P; ++q)
  {
    auto o = overlap(mine0, mine1, target(q), target(q + 1));
    if (q == rank)
    {
      plan.KeepFirst = o.second ? o.first - mine0 : 0;
      plan.KeepCount = o.second;
    }
    else if (o.second)
    {
      plan.Sends.push_back({ q, o.first - mine0, o.second });
    }
  }
  for (int r = 0; r < P; ++r)
  {
    auto o = overlap(target(rank), target(rank + 1), prefix[r], prefix[r + 1]);
    if (r != rank && o.second)
    {
      plan.Receives.push_back({ r, 0, o.second });
    }
  }
  return plan;
}

bool BalanceTriangles(Communicator& comm, const TriangleSoup& mine, TriangleSoup& out,
  BalanceStats* stats)
{
  const auto t0 = std::chrono::steady_clock::now();
  BalanceStats st;
  const int P = comm.Size(), rank = comm.Rank();
  st.TrianglesBefore = mine.Size();
  out.Clear();
  if (P <= 1)
  {
    out = mine;
    st.TrianglesAfter = out.Size();
    if (stats)
    {
      *stats = st;
    }
    return true;
  }

  // Every rank's count, gathered on 0 and sent back (point-to-point only).
  std::vector<std::uint64_t> counts(P, 0);
  counts[rank] = mine.Size();
  bool ok = true;
  if (rank == 0)
  {
    for (int r = 1; r < P && ok; ++r)
    {
      std::size_t got = 0;
      ok = comm.Receive(&counts[r], sizeof(std::uint64_t), r, TagCount, &got, nullptr) &&
        got == sizeof(std::uint64_t);
      st.BytesReceived += got;
      ++st.Messages;
    }
    for (int r = 1; r < P && ok; ++r)
    {
      ok = comm.Send(counts.data(), P * sizeof(std::uint64_t), r, TagCounts);
      st.BytesSent += P * sizeof(std::uint64_t);
      ++st.Messages;
    }
  }
  else
  {
    ok = comm.Send(&counts[rank], sizeof(std::uint64_t), 0, TagCount);
    std::size_t got = 0;
    ok = ok && comm.Receive(counts.data(), P * sizeof(std::uint64_t), 0, TagCounts, &got, nullptr);
    st.BytesSent += sizeof(std::uint64_t);
    st.BytesReceived += got;
    st.Messages += 2;
  }
  if (!ok)
  {
    return false;
  }

  const BalancePlan plan = PlanBalance(counts, rank);
  std::map<int, TriangleSoup> received;
  // Round k pairs every rank with rank+k (send) and rank-k (receive). Sizes
  // go by SendReceive; data only where there is some, and a rank that both
  // sends and receives does both at once, so blocking sends form no cycle.
  for (int k = 1; k < P && ok; ++k)
  {
    const int dest = (rank + k) % P, src = (rank - k + P) % P;
    TriangleSoup part;
    for (const BalanceTransfer& s : plan.Sends)
    {
      if (s.Peer == dest)
      {
        part.Append(mine, s.First, s.Count);
      }
    }
    const std::vector<std::uint8_t> sendBuf = part.Size() ? Serialize(part) : std::vector<std::uint8_t>();
    std::uint64_t sendSize = sendBuf.size(), recvSize = 0;
    std::size_t got = 0;
    ok = comm.SendReceive(&sendSize, sizeof(sendSize), dest, TagSize, &recvSize, sizeof(recvSize),
      src, TagSize, &got);
    st.BytesSent += sizeof(sendSize);
    st.BytesReceived += got;
    st.Messages += 1;
    if (!ok)
    {
      break;
    }
    // Each side decides from its own sizes, which the other side knows too:
    // send only if we have data for dest, receive only if src has data.
    std::vector<std::uint8_t> recvBuf(recvSize);
    got = 0;
    if (sendSize && recvSize)
    {
      ok = comm.SendReceive(sendBuf.data(), sendBuf.size(), dest, TagData, recvBuf.data(),
        recvBuf.size(), src, TagData, &got);
    }
    else if (sendSize)
    {
      ok = comm.Send(sendBuf.data(), sendBuf.size(), dest, TagData);
    }
    else if (recvSize)
    {
      ok = comm.Receive(recvBuf.data(), recvBuf.size(), src, TagData, &got, nullptr);
    }
    st.BytesSent += sendBuf.size();
    st.BytesReceived += got;
    st.Messages += (sendSize ? 1 : 0) + (recvSize ? 1 : 0);
    if (!recvSize)
    {
      continue;
    }
    ok = ok && got == recvSize && Deserialize(recvBuf, received[src]);
  }
  if (!ok)
  {
    return false;
  }

  // Global order: lower ranks' triangles, ours, higher ranks'.
  for (auto& kv : received)
  {
    if (kv.first < rank)
    {
      out.Append(kv.second, 0, kv.second.Size());
    }
  }
  out.Append(mine, plan.KeepFirst, plan.KeepCount);
  for (auto& kv : received)
  {
    if (kv.first > rank)
    {
      out.Append(kv.second, 0, kv.second.Size());
    }
  }
  st.TrianglesAfter = out.Size();
  st.Milliseconds =
    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (stats)
  {
    *stats = st;
  }
  return true;
}

RasterScene BuildBalancedScene(
  const TriangleSoup& soup, const RasterScene& like, BalancedSceneStorage& storage)
{
  RasterScene scene;
  scene.Camera = like.Camera;
  scene.Lights = like.Lights;
  scene.Width = like.Width;
  scene.Height = like.Height;
  const std::size_t nm = soup.Materials.size();
  storage.Points.assign(nm, {});
  storage.Normals.assign(nm, {});
  storage.Colors.assign(nm, {});
  storage.Triangles.assign(nm, {});
  for (std::size_t t = 0; t < soup.Size(); ++t)
  {
    const std::uint32_t m = soup.Material[t];
    auto& pts = storage.Points[m];
    pts.insert(pts.end(), soup.Points.begin() + 9 * t, soup.Points.begin() + 9 * t + 9);
    if (soup.Materials[m].HasNormals)
    {
      auto& nrm = storage.Normals[m];
      nrm.insert(nrm.end(), soup.Normals.begin() + 9 * t, soup.Normals.begin() + 9 * t + 9);
    }
    if (soup.Materials[m].HasColors)
    {
      auto& col = storage.Colors[m];
      col.insert(col.end(), soup.Colors.begin() + 12 * t, soup.Colors.begin() + 12 * t + 12);
    }
  }
  for (std::size_t m = 0; m < nm; ++m)
  {
    const std::size_t n = storage.Points[m].size() / 9;
    if (n == 0)
    {
      continue;
    }
    auto& tri = storage.Triangles[m];
    tri.resize(3 * n);
    for (std::size_t i = 0; i < 3 * n; ++i)
    {
      tri[i] = static_cast<std::uint32_t>(i);
    }
    const SoupMaterial& sm = soup.Materials[m];
    RasterMesh mesh;
    mesh.PointsDouble = storage.Points[m].data();
    mesh.NumberOfPoints = 3 * n;
    mesh.Triangles = tri.data();
    mesh.NumberOfTriangles = n;
    mesh.Normals = sm.HasNormals ? storage.Normals[m].data() : nullptr;
    mesh.Colors = sm.HasColors ? storage.Colors[m].data() : nullptr;
    std::copy(sm.Color, sm.Color + 4, mesh.Color);
    mesh.Material = sm.Material;
    mesh.BackfaceCulling = sm.BackfaceCulling != 0;
    mesh.FrontfaceCulling = sm.FrontfaceCulling != 0;
    mesh.Lighting = sm.Lighting != 0;
    // Bounds for the whole-mesh trivial reject, NaN points left out.
    double b[6] = { INFINITY, -INFINITY, INFINITY, -INFINITY, INFINITY, -INFINITY };
    const double* p = storage.Points[m].data();
    for (std::size_t i = 0; i < 3 * n; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        const double x = p[3 * i + k];
        if (std::isfinite(x))
        {
          b[2 * k] = std::min(b[2 * k], x);
          b[2 * k + 1] = std::max(b[2 * k + 1], x);
        }
      }
    }
    mesh.HasBounds = b[0] <= b[1] && b[2] <= b[3] && b[4] <= b[5];
    std::copy(b, b + 6, mesh.Bounds);
    scene.Meshes.push_back(mesh);
  }
  return scene;
}

} // namespace sortlast

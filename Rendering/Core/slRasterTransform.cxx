#include "slRasterTransform.h"

#include "slRasterSetup.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sortlast
{

void RasterVertices::Resize(std::size_t n)
{
  this->Fixed.resize(2 * n);
  this->WindowZ.resize(n);
  this->InvW.resize(n);
  this->Outcode.resize(n);
  this->EyePosition.resize(3 * n);
  this->EyeNormal.resize(3 * n);
  this->Rgba.resize(n);
  this->Lit.resize(n);
}

namespace
{
void Multiply4(const double a[16], const double b[16], double c[16])
{
  for (int i = 0; i < 4; ++i)
  {
    for (int j = 0; j < 4; ++j)
    {
      double s = 0;
      for (int k = 0; k < 4; ++k)
      {
        s += a[4 * i + k] * b[4 * k + j];
      }
      c[4 * i + j] = s;
    }
  }
}

bool Invert3(const double m[9], double inv[9])
{
  const double c00 = m[4] * m[8] - m[5] * m[7];
  const double c01 = m[5] * m[6] - m[3] * m[8];
  const double c02 = m[3] * m[7] - m[4] * m[6];
  const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
  if (!(std::fabs(det) > 0) || !std::isfinite(det))
  {
    return false;
  }
  const double id = 1.0 / det;
  inv[0] = c00 * id;
  inv[1] = (m[2] * m[7] - m[1] * m[8]) * id;
  inv[2] = (m[1] * m[5] - m[2] * m[4]) * id;
  inv[3] = c01 * id;
  inv[4] = (m[0] * m[8] - m[2] * m[6]) * id;
  inv[5] = (m[2] * m[3] - m[0] * m[5]) * id;
  inv[6] = c02 * id;
  inv[7] = (m[1] * m[6] - m[0] * m[7]) * id;
  inv[8] = (m[0] * m[4] - m[1] * m[3]) * id;
  return true;
}
} // namespace

std::uint16_t ComputeOutcode(double x, double y, double z, double w, int width, int height)
{
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w))
  {
    return OutNaN;
  }
  const double gx = RasterGuardBandPixels / std::max(1, width);
  const double gy = RasterGuardBandPixels / std::max(1, height);
  std::uint16_t oc = 0;
  oc |= (x < -w) ? OutLeft : 0;
  oc |= (x > w) ? OutRight : 0;
  oc |= (y < -w) ? OutBottom : 0;
  oc |= (y > w) ? OutTop : 0;
  oc |= (z < -w) ? OutNear : 0;
  oc |= (z > w) ? OutFar : 0;
  oc |= (x < -gx * w) ? OutGuardLeft : 0;
  oc |= (x > gx * w) ? OutGuardRight : 0;
  oc |= (y < -gy * w) ? OutGuardBottom : 0;
  oc |= (y > gy * w) ? OutGuardTop : 0;
  oc |= (w < RasterMinW) ? OutW : 0;
  return oc;
}

void ClipToWindow(double x, double y, double z, double w, int width, int height, std::int32_t& fx,
  std::int32_t& fy, float& wz, float& invW)
{
  const double iw = 1.0 / w;
  const double xw = (x * iw * 0.5 + 0.5) * width;
  const double yw = (y * iw * 0.5 + 0.5) * height;
  fx = SnapToFixed(xw);
  fy = SnapToFixed(yw);
  double zw = z * iw * 0.5 + 0.5;
  zw = zw < 0 ? 0 : (zw > 1 ? 1 : zw);
  wz = static_cast<float>(zw);
  invW = static_cast<float>(iw);
}

void PrepareMesh(const RasterMesh& mesh, const RasterCamera& camera, RasterMeshFrame& frame)
{
  // ModelView = View * Model, with the translation formed relative to the eye:
  // View = [R | tv], tv = -R eye (+ residual r = tv + R eye, ~0 for a proper view).
  const double* V = camera.View;
  const double* M = mesh.Matrix;
  const double* e = camera.Position;
  double R[9] = { V[0], V[1], V[2], V[4], V[5], V[6], V[8], V[9], V[10] };
  double residual[3];
  for (int i = 0; i < 3; ++i)
  {
    residual[i] = V[4 * i + 3] + (R[3 * i] * e[0] + R[3 * i + 1] * e[1] + R[3 * i + 2] * e[2]);
  }
  // Model columns: A (3x3), t; bottom row of M assumed (0 0 0 1) unless not.
  double* MV = frame.ModelView;
  const bool affine = M[12] == 0 && M[13] == 0 && M[14] == 0 && M[15] == 1;
  if (affine)
  {
    const double d[3] = { M[3] - e[0], M[7] - e[1], M[11] - e[2] };
    for (int i = 0; i < 3; ++i)
    {
      for (int j = 0; j < 3; ++j)
      {
        MV[4 * i + j] = R[3 * i] * M[j] + R[3 * i + 1] * M[4 + j] + R[3 * i + 2] * M[8 + j];
      }
      MV[4 * i + 3] = R[3 * i] * d[0] + R[3 * i + 1] * d[1] + R[3 * i + 2] * d[2] + residual[i];
    }
    MV[12] = V[12];
    MV[13] = V[13];
    MV[14] = V[14];
    MV[15] = V[15];
    if (!(V[12] == 0 && V[13] == 0 && V[14] == 0 && V[15] == 1))
    {
      Multiply4(V, M, MV);
    }
  }
  else
  {
    Multiply4(V, M, MV);
  }
  std::copy(camera.Projection, camera.Projection + 16, frame.Projection);
  Multiply4(frame.Projection, frame.ModelView, frame.ClipMatrix);

  const double A[9] = { MV[0], MV[1], MV[2], MV[4], MV[5], MV[6], MV[8], MV[9], MV[10] };
  double inv[9];
  if (!Invert3(A, inv))
  {
    std::fill(inv, inv + 9, 0.0);
  }
  // normal matrix = inverse transpose
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      frame.NormalMatrix[3 * i + j] = static_cast<float>(inv[3 * j + i]);
    }
  }

  // Trivial reject of the whole mesh from its bounding box.
  frame.Rejected = false;
  double b[6] = { 0, 0, 0, 0, 0, 0 };
  bool haveBounds = mesh.HasBounds;
  if (haveBounds)
  {
    std::copy(mesh.Bounds, mesh.Bounds + 6, b);
  }
  else if (mesh.NumberOfPoints > 0 && (mesh.PointsFloat || mesh.PointsDouble))
  {
    b[0] = b[2] = b[4] = std::numeric_limits<double>::infinity();
    b[1] = b[3] = b[5] = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < mesh.NumberOfPoints; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        const double v = mesh.PointsDouble ? mesh.PointsDouble[3 * i + k]
                                           : static_cast<double>(mesh.PointsFloat[3 * i + k]);
        // NaN compares false and is skipped: such vertices are dropped later.
        if (v < b[2 * k])
        {
          b[2 * k] = v;
        }
        if (v > b[2 * k + 1])
        {
          b[2 * k + 1] = v;
        }
      }
    }
    haveBounds = b[0] <= b[1] && b[2] <= b[3] && b[4] <= b[5];
  }
  if (!haveBounds)
  {
    return;
  }
  const double* P = frame.Projection;
  std::uint16_t all = 0xffff;
  for (int c = 0; c < 8; ++c)
  {
    const double p[3] = { b[(c & 1) ? 1 : 0], b[(c & 2) ? 3 : 2], b[(c & 4) ? 5 : 4] };
    double q[4];
    for (int i = 0; i < 4; ++i)
    {
      q[i] = MV[4 * i] * p[0] + MV[4 * i + 1] * p[1] + MV[4 * i + 2] * p[2] + MV[4 * i + 3];
    }
    double r[4];
    for (int i = 0; i < 4; ++i)
    {
      r[i] = P[4 * i] * q[0] + P[4 * i + 1] * q[1] + P[4 * i + 2] * q[2] + P[4 * i + 3] * q[3];
    }
    std::uint16_t oc = 0;
    oc |= (r[0] < -r[3]) ? OutLeft : 0;
    oc |= (r[0] > r[3]) ? OutRight : 0;
    oc |= (r[1] < -r[3]) ? OutBottom : 0;
    oc |= (r[1] > r[3]) ? OutTop : 0;
    oc |= (r[2] < -r[3]) ? OutNear : 0;
    oc |= (r[2] > r[3]) ? OutFar : 0;
    all &= oc;
  }
  // Only a plane all 8 corners lie beyond proves the mesh invisible (a box
  // behind the eye has w < 0 and flips the x/y tests, but never near/far:
  // a corner behind the eye is beyond the near plane in every projection
  // VTK builds, so the test stays conservative).
  frame.Rejected = (all & 0x3f) != 0;
}

void TransformPoint(const RasterMesh& mesh, const RasterMeshFrame& frame, std::size_t i, double clip[4])
{
  const double* C = frame.ClipMatrix;
  double p[3];
  for (int k = 0; k < 3; ++k)
  {
    p[k] = mesh.PointsDouble ? mesh.PointsDouble[3 * i + k] : static_cast<double>(mesh.PointsFloat[3 * i + k]);
  }
  // Same expression as TransformVertices, so both paths agree bit for bit.
  for (int r = 0; r < 4; ++r)
  {
    clip[r] = C[4 * r] * p[0] + C[4 * r + 1] * p[1] + C[4 * r + 2] * p[2] + C[4 * r + 3];
  }
}

void TransformVertices(const RasterMesh& mesh, const RasterMeshFrame& frame, int width, int height,
  std::size_t begin, std::size_t end, RasterVertices& out)
{
  const double* MV = frame.ModelView;
  const double* C = frame.ClipMatrix;
  const float* NM = frame.NormalMatrix;
  const std::uint32_t constant = static_cast<std::uint32_t>(mesh.Color[0]) |
    (static_cast<std::uint32_t>(mesh.Color[1]) << 8) |
    (static_cast<std::uint32_t>(mesh.Color[2]) << 16) |
    (static_cast<std::uint32_t>(mesh.Color[3]) << 24);
  const double gx = RasterGuardBandPixels / std::max(1, width);
  const double gy = RasterGuardBandPixels / std::max(1, height);
  const bool affineMV = MV[12] == 0 && MV[13] == 0 && MV[14] == 0 && MV[15] == 1;
  for (std::size_t i = begin; i < end; ++i)
  {
    const std::size_t o = frame.VertexBase + i;
    double p0, p1, p2;
    if (mesh.PointsDouble)
    {
      p0 = mesh.PointsDouble[3 * i];
      p1 = mesh.PointsDouble[3 * i + 1];
      p2 = mesh.PointsDouble[3 * i + 2];
    }
    else
    {
      p0 = mesh.PointsFloat[3 * i];
      p1 = mesh.PointsFloat[3 * i + 1];
      p2 = mesh.PointsFloat[3 * i + 2];
    }
    const double ex = MV[0] * p0 + MV[1] * p1 + MV[2] * p2 + MV[3];
    const double ey = MV[4] * p0 + MV[5] * p1 + MV[6] * p2 + MV[7];
    const double ez = MV[8] * p0 + MV[9] * p1 + MV[10] * p2 + MV[11];
    const double ew = affineMV ? 1.0 : MV[12] * p0 + MV[13] * p1 + MV[14] * p2 + MV[15];
    const double cx = C[0] * p0 + C[1] * p1 + C[2] * p2 + C[3];
    const double cy = C[4] * p0 + C[5] * p1 + C[6] * p2 + C[7];
    const double cz = C[8] * p0 + C[9] * p1 + C[10] * p2 + C[11];
    const double cw = C[12] * p0 + C[13] * p1 + C[14] * p2 + C[15];
    std::uint16_t oc;
    if (!(std::fabs(cx) + std::fabs(cy) + std::fabs(cz) + std::fabs(cw) <
          std::numeric_limits<double>::infinity()))
    {
      oc = OutNaN;
    }
    else
    {
      oc = 0;
      oc |= (cx < -cw) ? OutLeft : 0;
      oc |= (cx > cw) ? OutRight : 0;
      oc |= (cy < -cw) ? OutBottom : 0;
      oc |= (cy > cw) ? OutTop : 0;
      oc |= (cz < -cw) ? OutNear : 0;
      oc |= (cz > cw) ? OutFar : 0;
      oc |= (cx < -gx * cw) ? OutGuardLeft : 0;
      oc |= (cx > gx * cw) ? OutGuardRight : 0;
      oc |= (cy < -gy * cw) ? OutGuardBottom : 0;
      oc |= (cy > gy * cw) ? OutGuardTop : 0;
      oc |= (cw < RasterMinW) ? OutW : 0;
    }
    out.Outcode[o] = oc;
    if ((oc & (OutClipMask | OutNaN)) == 0)
    {
      ClipToWindow(cx, cy, cz, cw, width, height, out.Fixed[2 * o], out.Fixed[2 * o + 1],
        out.WindowZ[o], out.InvW[o]);
    }
    const double iew = affineMV ? 1.0 : ((ew != 0) ? 1.0 / ew : 0.0);
    float* ep = &out.EyePosition[3 * o];
    ep[0] = static_cast<float>(ex * iew);
    ep[1] = static_cast<float>(ey * iew);
    ep[2] = static_cast<float>(ez * iew);
    float* en = &out.EyeNormal[3 * o];
    if (mesh.Normals)
    {
      const float* n = mesh.Normals + 3 * i;
      float nx = NM[0] * n[0] + NM[1] * n[1] + NM[2] * n[2];
      float ny = NM[3] * n[0] + NM[4] * n[1] + NM[5] * n[2];
      float nz = NM[6] * n[0] + NM[7] * n[1] + NM[8] * n[2];
      const float l2 = nx * nx + ny * ny + nz * nz;
      const float il = l2 > 0 ? 1.0f / std::sqrt(l2) : 0.0f;
      en[0] = nx * il;
      en[1] = ny * il;
      en[2] = nz * il;
    }
    else
    {
      en[0] = en[1] = en[2] = 0.0f;
    }
    if (mesh.Colors)
    {
      const std::uint8_t* c = mesh.Colors + 4 * i;
      out.Rgba[o] = static_cast<std::uint32_t>(c[0]) | (static_cast<std::uint32_t>(c[1]) << 8) |
        (static_cast<std::uint32_t>(c[2]) << 16) | (static_cast<std::uint32_t>(c[3]) << 24);
    }
    else
    {
      out.Rgba[o] = constant;
    }
  }
}

} // namespace sortlast

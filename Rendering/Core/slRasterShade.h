// SortLast rasterizer core: illumination (VTK's OpenGL2 polygon lighting).
//
// The model is the one vtkOpenGLPolyDataMapper's fragment shader evaluates,
// in eye (view) coordinates, with n the unit normal (flipped towards the
// viewer for back faces: two-sided lighting) and colours in [0, 1]:
//   ambient  = Ambient * (vertex colour or AmbientColor)
//   diffuse  = Diffuse * (vertex colour or DiffuseColor)
//   specular = Specular * SpecularColor
//   no light:        ambient + diffuse
//   one headlight of intensity 1 ("light complexity 1"):
//                    df = max(1e-6, n.z); sf = df^SpecularPower
//                    ambient + df diffuse L + sf specular L
//   otherwise (directional lights l_i travelling along d_i, colour L_i =
//   intensity * colour):
//                    df_i = max(0, -n.d_i);  r_i = reflect(d_i, n)
//                    sf_i = df_i > 0 ? max(1e-5, r_i . normalize(-p))^SpecularPower : 0
//                    ambient + diffuse sum(df_i L_i) + specular sum(sf_i L_i)
// then clamped to [0, 1] and rounded to 8 bits. Alpha = Opacity * vertex alpha.
//
// Where it is evaluated is the shading mode (slRasterScene.h): per vertex
// (Gouraud, then interpolated), once per triangle at its centroid with the
// face normal (flat), or per pixel from interpolated normal and position
// (Phong, a deferred pass over the visibility buffer the rasterizer wrote).
//
// Does not: positional light attenuation, spot cones, textures, PBR.
#ifndef slRasterShade_h
#define slRasterShade_h

#include "slRasterScene.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace sortlast
{

struct RasterLighting
{
  int Complexity = 0;           // 0 none, 1 single headlight, 2 directional lights
  std::vector<float> Direction; // 3 per light: direction of travel, eye coordinates, unit
  std::vector<float> Color;     // 3 per light: intensity * colour
  int NumberOfLights() const { return static_cast<int>(this->Color.size() / 3); }
};

struct RasterShadeMaterial
{
  float Ambient = 0, Diffuse = 1, Specular = 0, Power = 1, Opacity = 1;
  float AmbientColor[3] = { 1, 1, 1 }; // Ambient * colour (used without vertex colours)
  float DiffuseColor[3] = { 1, 1, 1 };
  float SpecularColor[3] = { 0, 0, 0 }; // Specular * colour
  bool VertexColors = false;
};

/// Light directions in eye coordinates from the scene's lights (view
/// matrix for scene lights; camera-light coordinates are eye coordinates
/// up to scale for camera lights).
void PrepareLighting(const RasterScene& scene, RasterLighting& lighting);

void PrepareShadeMaterial(const RasterMesh& mesh, RasterShadeMaterial& m);

/// x^p for x in (0, 1], p >= 0 (specular terms): exp2(p log2 x) with
/// polynomial log2 / exp2 (relative error ~1e-5, far below an 8-bit level),
/// no libm call. x <= 0 gives 0 (p > 0) or 1 (p == 0).
inline float RasterPow(float x, float p)
{
  if (!(x > 0.0f))
  {
    return p == 0.0f ? 1.0f : 0.0f;
  }
  // log2: x = m 2^e, m in [1, 2)
  std::uint32_t bits;
  std::memcpy(&bits, &x, 4);
  const int e = static_cast<int>((bits >> 23) & 0xff) - 127;
  bits = (bits & 0x007fffffu) | 0x3f800000u;
  float m;
  std::memcpy(&m, &bits, 4);
  // log2(m) on [1, 2) via t = (m - 1) / (m + 1): log2 m = 2/ln2 (t + t^3/3 + t^5/5 + t^7/7 + t^9/9)
  const float t = (m - 1.0f) / (m + 1.0f);
  const float t2 = t * t;
  const float lg = static_cast<float>(e) +
    t * (2.8853900817779268f +
          t2 * (0.9617966939259756f + t2 * (0.5770780163555854f + t2 * (0.4121985831111324f +
                                                                        t2 * 0.3205988979753252f))));
  float y = p * lg;
  if (y < -126.0f)
  {
    return 0.0f;
  }
  if (y > 0.0f)
  {
    y = 0.0f; // x <= 1 in every use; guard against rounding above 1
  }
  // exp2(y) = 2^i 2^f, i = floor(y), f in [0, 1)
  float fi = static_cast<float>(static_cast<int>(y)); // trunc; floor for y <= 0 below
  fi = fi > y ? fi - 1.0f : fi;
  const float f = y - fi;
  const float ef = 1.0f +
    f * (0.6931471805599453f +
          f * (0.2402265069591007f +
                f * (0.0555041086648216f + f * (0.0096181291076285f + f * (0.0013333558146428f +
                                                                      f * 0.0001540353039338f)))));
  const std::uint32_t eb = static_cast<std::uint32_t>(static_cast<int>(fi) + 127) << 23;
  float scale;
  std::memcpy(&scale, &eb, 4);
  return ef * scale;
}

inline std::uint32_t PackColor(float r, float g, float b, float a)
{
  auto q = [](float v) -> std::uint32_t {
    v = v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v);
    return static_cast<std::uint32_t>(v * 255.0f + 0.5f);
  };
  return q(r) | (q(g) << 8) | (q(b) << 16) | (q(a) << 24);
}

/// Lit colour of a surface point: unit normal n (already facing the viewer
/// for two-sided lighting), eye position p, base colour rgba8.
inline std::uint32_t ShadePoint(const RasterLighting& L, const RasterShadeMaterial& m,
  const float n[3], const float p[3], std::uint32_t rgba8)
{
  float ambient[3], diffuse[3];
  float alpha = m.Opacity;
  if (m.VertexColors)
  {
    const float s = 1.0f / 255.0f;
    const float c[3] = { (rgba8 & 0xff) * s, ((rgba8 >> 8) & 0xff) * s, ((rgba8 >> 16) & 0xff) * s };
    for (int k = 0; k < 3; ++k)
    {
      ambient[k] = m.Ambient * c[k];
      diffuse[k] = m.Diffuse * c[k];
    }
    alpha *= (rgba8 >> 24) * s;
  }
  else
  {
    for (int k = 0; k < 3; ++k)
    {
      ambient[k] = m.AmbientColor[k];
      diffuse[k] = m.DiffuseColor[k];
    }
  }
  if (L.Complexity == 0)
  {
    return PackColor(ambient[0] + diffuse[0], ambient[1] + diffuse[1], ambient[2] + diffuse[2], alpha);
  }
  if (L.Complexity == 1)
  {
    const float df = n[2] > 1e-6f ? n[2] : 1e-6f;
    const float* lc = L.Color.data();
    float r = ambient[0] + df * diffuse[0] * lc[0];
    float g = ambient[1] + df * diffuse[1] * lc[1];
    float b = ambient[2] + df * diffuse[2] * lc[2];
    if (m.Specular > 0)
    {
      const float sf = RasterPow(df, m.Power);
      r += sf * m.SpecularColor[0] * lc[0];
      g += sf * m.SpecularColor[1] * lc[1];
      b += sf * m.SpecularColor[2] * lc[2];
    }
    return PackColor(r, g, b, alpha);
  }
  float dsum[3] = { 0, 0, 0 }, ssum[3] = { 0, 0, 0 };
  float v[3] = { 0, 0, 1 };
  if (m.Specular > 0)
  {
    const float l2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    if (l2 > 0)
    {
      const float il = -1.0f / std::sqrt(l2);
      v[0] = p[0] * il;
      v[1] = p[1] * il;
      v[2] = p[2] * il;
    }
  }
  const int nl = L.NumberOfLights();
  for (int i = 0; i < nl; ++i)
  {
    const float* d = &L.Direction[3 * i];
    const float* lc = &L.Color[3 * i];
    const float nd = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
    const float df = -nd > 0 ? -nd : 0.0f;
    if (df <= 0)
    {
      continue;
    }
    dsum[0] += df * lc[0];
    dsum[1] += df * lc[1];
    dsum[2] += df * lc[2];
    if (m.Specular > 0)
    {
      const float r[3] = { d[0] - 2 * nd * n[0], d[1] - 2 * nd * n[1], d[2] - 2 * nd * n[2] };
      float rv = r[0] * v[0] + r[1] * v[1] + r[2] * v[2];
      rv = rv > 1e-5f ? rv : 1e-5f;
      const float sf = RasterPow(rv, m.Power);
      ssum[0] += sf * lc[0];
      ssum[1] += sf * lc[1];
      ssum[2] += sf * lc[2];
    }
  }
  return PackColor(ambient[0] + diffuse[0] * dsum[0] + m.SpecularColor[0] * ssum[0],
    ambient[1] + diffuse[1] * dsum[1] + m.SpecularColor[1] * ssum[1],
    ambient[2] + diffuse[2] * dsum[2] + m.SpecularColor[2] * ssum[2], alpha);
}

/// Gouraud's per-vertex lighting of n vertices (eye positions and unit
/// normals, 3 floats each; base colours): each normal is first turned
/// towards the viewer (two-sided lighting), then lit with ShadePoint into
/// lit[]. avx512: 16 vertices at a time (the caller checks the CPU), the
/// same operations in the same order, so every bit equals the scalar loop.
void ShadeVertices(const RasterLighting& L, const RasterShadeMaterial& m, bool parallel,
  const float* eyePosition, const float* eyeNormal, const std::uint32_t* rgba, std::uint32_t* lit,
  std::size_t n, bool avx512);

} // namespace sortlast

#endif

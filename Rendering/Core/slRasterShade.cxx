#include "slRasterShade.h"

#include <cmath>

namespace sortlast
{

void PrepareLighting(const RasterScene& scene, RasterLighting& lighting)
{
  lighting.Direction.clear();
  lighting.Color.clear();
  const double* V = scene.Camera.View;
  for (const RasterLight& l : scene.Lights)
  {
    double d[3] = { 0, 0, -1 };
    if (l.Type != RasterLightType::Headlight)
    {
      double w[3] = { l.FocalPoint[0] - l.Position[0], l.FocalPoint[1] - l.Position[1],
        l.FocalPoint[2] - l.Position[2] };
      if (l.Type == RasterLightType::SceneLight)
      {
        for (int i = 0; i < 3; ++i)
        {
          d[i] = V[4 * i] * w[0] + V[4 * i + 1] * w[1] + V[4 * i + 2] * w[2];
        }
      }
      else
      {
        d[0] = w[0];
        d[1] = w[1];
        d[2] = w[2];
      }
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(len > 0) || !std::isfinite(len))
      {
        continue; // a light without a direction lights nothing
      }
      for (double& c : d)
      {
        c /= len;
      }
    }
    for (int i = 0; i < 3; ++i)
    {
      lighting.Direction.push_back(static_cast<float>(d[i]));
      lighting.Color.push_back(static_cast<float>(l.Color[i] * l.Intensity));
    }
  }
  const int n = lighting.NumberOfLights();
  if (n == 0)
  {
    lighting.Complexity = 0;
  }
  else if (n == 1 && scene.Lights.size() == 1 && scene.Lights[0].Type == RasterLightType::Headlight &&
    scene.Lights[0].Intensity == 1.0)
  {
    lighting.Complexity = 1;
  }
  else
  {
    lighting.Complexity = 2;
  }
}

void PrepareShadeMaterial(const RasterMesh& mesh, RasterShadeMaterial& m)
{
  const RasterMaterial& p = mesh.Material;
  m.Ambient = static_cast<float>(p.Ambient);
  m.Diffuse = static_cast<float>(p.Diffuse);
  m.Specular = static_cast<float>(p.Specular);
  m.Power = static_cast<float>(p.SpecularPower);
  m.Opacity = static_cast<float>(p.Opacity);
  m.VertexColors = mesh.Colors != nullptr;
  const float s = 1.0f / 255.0f;
  for (int k = 0; k < 3; ++k)
  {
    // Without per-point colours the mesh's one colour (Color) is the
    // material's colour as the adapter filled it; AmbientColor/DiffuseColor
    // scale it (both default to white).
    m.AmbientColor[k] = static_cast<float>(p.Ambient * p.AmbientColor[k]) * (mesh.Color[k] * s);
    m.DiffuseColor[k] = static_cast<float>(p.Diffuse * p.DiffuseColor[k]) * (mesh.Color[k] * s);
    m.SpecularColor[k] = static_cast<float>(p.Specular * p.SpecularColor[k]);
  }
  if (!m.VertexColors)
  {
    m.Opacity *= mesh.Color[3] * s;
  }
}

} // namespace sortlast

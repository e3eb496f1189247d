// SortLast rendering core: the image every stage hands to the next.
//
// An ImageRGBAZ is what the rasterizer writes and the compositor merges:
// RGBA8 colour and float32 depth per pixel, rows stored bottom row first
// (the order of glReadPixels and vtkRenderWindow::GetRGBACharPixelData).
// Depth is window z in [0, 1] in OpenGL's convention (glDepthRange(0,1)):
// 0 at the near plane, 1 at the far plane, and 1 where nothing was drawn,
// so it can be composited with VTK's own z-buffer.
//
// Not here: any notion of ranks, MPI, VTK or OpenGL.
#ifndef slImage_h
#define slImage_h

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

struct ImageRGBAZ
{
  int Width = 0;
  int Height = 0;
  std::vector<std::uint8_t> Color; // 4 * Width * Height, RGBA
  std::vector<float> Depth;        // Width * Height, 1.0 = background

  std::size_t NumberOfPixels() const
  {
    return static_cast<std::size_t>(this->Width) * static_cast<std::size_t>(this->Height);
  }

  /// Reallocates to w x h (negative sizes are taken as 0); contents undefined.
  void Resize(int w, int h);

  /// Fills every pixel with the colour and depth given.
  void Clear(const std::uint8_t rgba[4], float depth = 1.0f);

  /// Pixels whose depth is below 1 (something was drawn there).
  std::size_t CountActivePixels() const;
};

} // namespace sortlast

#endif

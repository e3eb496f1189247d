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

/// Optional hint about where an image's active pixels are (see
/// ImageRGBAZ::Bounds). Default: not known.
struct ImageBounds
{
  /// When false (the default) nothing is known: any pixel may be active.
  bool Known = false;
  /// Half-open rectangle [X0, X1) x [Y0, Y1) in pixels (row 0 = bottom row);
  /// may be empty (X0 >= X1 or Y0 >= Y1: nothing was drawn) and may be larger
  /// than the active pixels' bounding box (conservative is fine); it is
  /// clipped to the image by its users.
  int X0 = 0, Y0 = 0, X1 = 0, Y1 = 0;
  /// The value of every pixel outside the rectangle: this colour and depth
  /// exactly 1.0f (what the renderer cleared to).
  std::uint8_t ClearColor[4] = { 0, 0, 0, 0 };
  /// Stronger, optional (default false): every INACTIVE pixel inside the
  /// rectangle is exactly (ClearColor, 1.0f) too, i.e. no pixel of the image
  /// has depth >= 1 with another colour or depth. A renderer may set it when
  /// it only writes fragments of depth < 1 over its clear (a fragment landing
  /// at exactly 1.0 under GL_LEQUAL breaks it). With ClearColor equal to the
  /// compositor's background the compositor then canonicalises nothing of
  /// this image. Wrongly set: inactive pixels keep their wrong colour or
  /// depth in the composite.
  bool InsideCanonical = false;
  /// Weaker outside (default false): the pixels outside the rectangle are
  /// (ClearColor, 1.0f) BY DEFINITION, whatever the arrays hold there
  /// (inactive values: depth >= 1, maybe another colour or depth). What the
  /// compositor returns with CompositeOptions::BoundedResult when rank 0's
  /// own image had a hint of another clear colour. A consumer reads only inside the rectangle (the
  /// depths outside stay inactive, so an active-pixel scan is still right),
  /// or calls ImageRGBAZ::FillOutsideBounds() first.
  bool OutsideImplied = false;
};

struct ImageRGBAZ
{
  int Width = 0;
  int Height = 0;
  std::vector<std::uint8_t> Color; // 4 * Width * Height, RGBA
  std::vector<float> Depth;        // Width * Height, 1.0 = background

  /// Optional, filled by whoever drew the image (the rasterizer may; nothing
  /// requires it): when Bounds.Known, every pixel outside the rectangle is
  /// exactly (Bounds.ClearColor, 1.0f) (with Bounds.OutsideImplied: is
  /// defined to be, and inactive in the arrays). The compositor then neither scans nor
  /// canonicalises the outside (with ClearColor equal to its background).
  /// A wrong hint (an active pixel outside) gives a wrong composite. Resize()
  /// and Clear() reset it to not known; code that writes pixels outside the
  /// rectangle must update or reset it. Copied with the image.
  ImageBounds Bounds;

  std::size_t NumberOfPixels() const
  {
    return static_cast<std::size_t>(this->Width) * static_cast<std::size_t>(this->Height);
  }

  /// Reallocates to w x h (negative sizes are taken as 0); contents undefined.
  void Resize(int w, int h);

  /// Fills every pixel with the colour and depth given.
  void Clear(const std::uint8_t rgba[4], float depth = 1.0f);

  /// Sets Bounds to the exact bounding rectangle of the active pixels when
  /// every other pixel is (clear, 1.0f), with InsideCanonical true (it
  /// checked every pixel); otherwise leaves Bounds not known.
  /// Reads the whole image (for tests and tools; a renderer knows its bounds).
  void ComputeBounds(const std::uint8_t clear[4]);

  /// When Bounds.Known, writes (Bounds.ClearColor, 1.0f) into every pixel
  /// outside the rectangle and clears Bounds.OutsideImplied: the arrays then
  /// hold what the bounds define. Nothing when Bounds is not known.
  void FillOutsideBounds();

  /// Pixels whose depth is below 1 (something was drawn there; a NaN is
  /// not). A read of the depth buffer at the machine's speed: AVX-512 or
  /// AVX2 compare masks where the CPU has them (slZMerge.h SetKernelSimd
  /// chooses), else a scalar loop; the same count at every level.
  std::size_t CountActivePixels() const;
};

} // namespace sortlast

#endif

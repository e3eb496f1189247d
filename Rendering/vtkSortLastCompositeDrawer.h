/**
 * @class   vtkSortLastCompositeDrawer
 * @brief   draws a software composite (RGBA8 + float depth) into OpenGL
 *
 * vtkSortLastRenderPass hands rank 0's composite to OpenGL with this class:
 * colour and depth where the image has depth < 1, the framebuffer's colour
 * kept elsewhere (the background the camera pass cleared or drew: solid,
 * gradient or texture), only inside the `active` rectangle.
 *
 * Two methods, the same pixels:
 * - UPLOAD: read back the target's colour inside the rectangle (one pixel
 *   of it when the renderer cleared to a solid colour), put the image's
 *   covered pixels over it on the CPU and write colour and depth
 *   straight into the target framebuffer's own textures (glTexSubImage2D).
 *   Depth outside the covered pixels becomes 1 and stencil 0 (the cleared
 *   values). Needs a bound framebuffer object whose attachments are
 *   single-sample textures: RGBA8 colour, depth of 24 bits (with or without
 *   8 stencil bits), 32 bits or 32-bit float; VTK's render framebuffer is one. With
 *   llvmpipe it costs well under half of SHADER, whose fragment shader writes
 *   gl_FragDepth and discards (slow paths there).
 * - SHADER: upload colour and depth textures and draw a quad whose fragment
 *   shader discards uncovered pixels: any framebuffer, depth and stencil
 *   outside the covered pixels untouched.
 * AUTOMATIC (the default) uses UPLOAD where the framebuffer allows it and the
 * caller does not need the depth outside kept, else SHADER; an UPLOAD that
 * OpenGL refuses falls back to SHADER for the rest of the session (warned
 * once). GetLastMethod() says what the last Draw() used.
 *
 * Depth in a fixed-point buffer of b bits: UPLOAD converts as OpenGL
 * specifies, round(z (2^b - 1)); SHADER's gl_FragDepth is converted by the
 * driver (the two may differ by a unit there). Colour is exact either way.
 * Needs the render window's OpenGL context current, as any vtkRenderPass.
 */
#ifndef vtkSortLastCompositeDrawer_h
#define vtkSortLastCompositeDrawer_h

#include "SortLastRenderingModule.h"
#include "vtkObject.h"

#include "slImage.h"       // sortlast::ImageRGBAZ in the API
#include "slSparseImage.h" // sortlast::PixelRect in the API

#include <memory>

class vtkRenderer;
class vtkWindow;

class SORTLASTRENDERING_EXPORT vtkSortLastCompositeDrawer : public vtkObject
{
public:
  static vtkSortLastCompositeDrawer* New();
  vtkTypeMacro(vtkSortLastCompositeDrawer, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum Methods
  {
    NONE = -1, // nothing drawn (empty rectangle)
    AUTOMATIC = 0,
    UPLOAD = 1,
    SHADER = 2
  };

  ///@{
  /// How to draw: AUTOMATIC (default), UPLOAD (falls back to SHADER where the
  /// framebuffer does not allow it: the same as AUTOMATIC) or SHADER.
  vtkSetClampMacro(Method, int, AUTOMATIC, SHADER);
  vtkGetMacro(Method, int);
  ///@}

  /// The method the last Draw() used (NONE if it drew nothing).
  vtkGetMacro(LastMethod, int);
  static const char* GetMethodName(int method);

  /// The depth buffer the last UPLOAD wrote: "d24s8" (24-bit depth +
  /// stencil: converted by OpenGL pixel by pixel), "d24", "d32" (normalized
  /// 32-bit), "d32f" (float); "" after SHADER or nothing drawn.
  const char* GetLastDepthFormat() const { return this->LastDepthFormat; }

  /**
   * Draws `image`'s pixels with depth < 1 inside `active` (image pixel
   * coordinates) into the framebuffer currently bound for drawing, the
   * image's lower-left corner at window pixel (x0, y0). keepDepthOutside:
   * leave the framebuffer's depth untouched where the image is uncovered
   * (forces SHADER). False if neither method could draw.
   */
  bool Draw(vtkRenderer* ren, int x0, int y0, const sortlast::ImageRGBAZ& image,
    const sortlast::PixelRect& active, bool keepDepthOutside = false);

  void ReleaseGraphicsResources(vtkWindow* w);

protected:
  vtkSortLastCompositeDrawer();
  ~vtkSortLastCompositeDrawer() override;

  int Method = AUTOMATIC;
  int LastMethod = NONE;
  const char* LastDepthFormat = "";

private:
  vtkSortLastCompositeDrawer(const vtkSortLastCompositeDrawer&) = delete;
  void operator=(const vtkSortLastCompositeDrawer&) = delete;

  struct vtkInternals;
  std::unique_ptr<vtkInternals> Internals;
};

#endif

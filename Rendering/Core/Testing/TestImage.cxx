#include "slCheck.h"
#include "slImage.h"

int main()
{
  sortlast::ImageRGBAZ im;
  im.Resize(3, 2);
  SL_CHECK(im.NumberOfPixels() == 6 && im.Color.size() == 24 && im.Depth.size() == 6);
  const unsigned char bg[4] = { 1, 2, 3, 4 };
  im.Clear(bg);
  SL_CHECK(im.CountActivePixels() == 0);
  SL_CHECK(im.Color[20] == 1 && im.Color[23] == 4);
  im.Depth[5] = 0.5f;
  SL_CHECK(im.CountActivePixels() == 1);
  im.Resize(-1, 4);
  SL_CHECK(im.Width == 0 && im.NumberOfPixels() == 0);
  return sortlast::test::Result();
}

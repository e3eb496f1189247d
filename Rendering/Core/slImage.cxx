#include "slImage.h"

#include <algorithm>

namespace sortlast
{

void ImageRGBAZ::Resize(int w, int h)
{
  this->Width = std::max(0, w);
  this->Height = std::max(0, h);
  this->Color.resize(4 * this->NumberOfPixels());
  this->Depth.resize(this->NumberOfPixels());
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
}

std::size_t ImageRGBAZ::CountActivePixels() const
{
  return static_cast<std::size_t>(
    std::count_if(this->Depth.begin(), this->Depth.end(), [](float z) { return z < 1.0f; }));
}

} // namespace sortlast

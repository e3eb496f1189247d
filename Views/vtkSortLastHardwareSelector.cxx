#include "vtkSortLastHardwareSelector.h"

#include "vtkObjectFactory.h"
#include "vtkSortLastRenderPass.h"

vtkStandardNewMacro(vtkSortLastHardwareSelector);

void vtkSortLastHardwareSelector::SavePixelBuffer(int passNo)
{
  if (this->SortLastPass && this->Renderer)
  {
    this->SortLastPass->CompositeSelectionFramebuffer(this->Renderer);
  }
  this->Superclass::SavePixelBuffer(passNo);
}

void vtkSortLastHardwareSelector::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "SortLastPass: " << this->SortLastPass << "\n";
}

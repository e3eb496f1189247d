#include "vtkSortLastHardwareSelector.h"

#include "vtkDataObject.h"
#include "vtkObjectFactory.h"
#include "vtkSortLastRenderPass.h"

vtkStandardNewMacro(vtkSortLastHardwareSelector);

vtkSortLastHardwareSelector::vtkSortLastHardwareSelector()
{
  // vtkPVHardwareSelector takes each pixel's rank from the data's vtkProcessId
  // array, looked up on rank 0 with the composited point ids: rank 0's own
  // array, so every selected cell would be attributed to rank 0. This view
  // never moves geometry between ranks, so the composited process pass (the
  // rank that drew the pixel) is the owner.
  this->SetUseProcessIdFromData(false);
}

void vtkSortLastHardwareSelector::SavePixelBuffer(int passNo)
{
  if (this->SortLastPass && this->Renderer)
  {
    // Point selections draw their ID passes without depth (measured: depth
    // stays at its old value), so those are composited by rank order.
    this->SortLastPass->CompositeSelectionFramebuffer(
      this->Renderer, this->FieldAssociation != vtkDataObject::FIELD_ASSOCIATION_POINTS);
  }
  this->Superclass::SavePixelBuffer(passNo);
}

void vtkSortLastHardwareSelector::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "SortLastPass: " << this->SortLastPass << "\n";
}

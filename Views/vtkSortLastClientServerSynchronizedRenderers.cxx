#include "vtkSortLastClientServerSynchronizedRenderers.h"

#include "vtkMultiProcessController.h"
#include "vtkMultiProcessStream.h"
#include "vtkObjectFactory.h"
#include "vtkSortLastRenderPass.h"

#include <string>

vtkStandardNewMacro(vtkSortLastClientServerSynchronizedRenderers);

void vtkSortLastClientServerSynchronizedRenderers::SetSortLastPass(vtkSortLastRenderPass* pass)
{
  this->Pass = pass;
}

// On the client (master): the image arrives, then the statistics.
void vtkSortLastClientServerSynchronizedRenderers::MasterEndRender()
{
  this->Superclass::MasterEndRender();
  vtkMultiProcessStream stream;
  this->ParallelController->Receive(stream, 1, FRAME_STATISTICS_TAG);
  std::string stats;
  stream >> stats;
  if (this->Pass)
  {
    this->Pass->SetRemoteFrameStatistics(stats);
  }
}

// On the server root (slave): send the image, then the statistics.
void vtkSortLastClientServerSynchronizedRenderers::SlaveEndRender()
{
  this->Superclass::SlaveEndRender();
  vtkMultiProcessStream stream;
  stream << std::string(this->Pass ? this->Pass->GetFrameStatistics() : "{}");
  this->ParallelController->Send(stream, 1, FRAME_STATISTICS_TAG);
}

void vtkSortLastClientServerSynchronizedRenderers::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Pass: " << this->Pass.GetPointer() << "\n";
}

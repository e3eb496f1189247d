#include "vtkSortLastCompositor.h"

#include "vtkCommunicator.h"
#include "vtkMPICommunicator.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkSortLastControllerCommunicator.h"

#include "slCompositor.h"

namespace
{
// The controller communicator plus Probe (slCommunicator.h) over MPI's
// Iprobe, which dynamic pairing's root uses to see every rank that is ready
// (without MPI, Probe says false and the root pairs ranks in arrival order).
class ProbingCommunicator : public vtkSortLastControllerCommunicator
{
public:
  explicit ProbingCommunicator(vtkMultiProcessController* c)
    : vtkSortLastControllerCommunicator(c)
    , Mpi(c ? vtkMPICommunicator::SafeDownCast(c->GetCommunicator()) : nullptr)
  {
  }
  bool Probe(int source, int tag) override
  {
    if (!this->Mpi)
    {
      return false;
    }
    int flag = 0, actual = 0;
    const int src = source == AnySource ? vtkMultiProcessController::ANY_SOURCE : source;
    return this->Mpi->Iprobe(src, vtkSortLastCompositor::TAG_BASE + tag, &flag, &actual) != 0 &&
      flag != 0;
  }

private:
  vtkMPICommunicator* Mpi;
};
} // namespace

struct vtkSortLastCompositor::Internals
{
  std::unique_ptr<sortlast::Compositor> Algorithms[4];
  sortlast::CompositeStats Stats;
};

vtkStandardNewMacro(vtkSortLastCompositor);

vtkSortLastCompositor::vtkSortLastCompositor()
  : Internal(new Internals)
{
  this->SetController(vtkMultiProcessController::GetGlobalController());
}

vtkSortLastCompositor::~vtkSortLastCompositor()
{
  this->SetController(nullptr);
}

void vtkSortLastCompositor::SetController(vtkMultiProcessController* c)
{
  vtkSetObjectBodyMacro(Controller, vtkMultiProcessController, c);
}

bool vtkSortLastCompositor::Composite(sortlast::ImageRGBAZ& image)
{
  auto& slot = this->Internal->Algorithms[this->Algorithm];
  if (!slot)
  {
    slot = sortlast::CreateCompositor(static_cast<sortlast::CompositeAlgorithm>(this->Algorithm));
  }
  const bool single = !this->Controller || this->Controller->GetNumberOfProcesses() <= 1;
  ProbingCommunicator comm(single ? nullptr : this->Controller);
  sortlast::CompositeOptions options;
  options.Sparse = this->Sparse;
  options.BoundedResult = this->BoundedResult;
  for (int i = 0; i < 4; ++i)
  {
    options.Background[i] = this->BackgroundColor[i];
  }
  const bool ok = slot->Composite(comm, image, options, &this->Internal->Stats);
  const sortlast::CompositeStats& s = this->Internal->Stats;
  this->BytesSent = s.BytesSent;
  this->BytesReceived = s.BytesReceived;
  this->MessagesSent = s.MessagesSent;
  this->MessagesReceived = s.MessagesReceived;
  this->CompositeTime = s.TotalMs;
  if (!ok)
  {
    vtkErrorMacro("Composite failed on rank "
      << comm.Rank() << " of " << comm.Size()
      << ": the ranks' image sizes disagree (this rank: " << image.Width << " x " << image.Height
      << ", " << image.Color.size() << " colour bytes, " << image.Depth.size()
      << " depths) or a message was malformed.");
  }
  return ok;
}

double vtkSortLastCompositor::GetCheckTime() const
{
  return this->Internal->Stats.CheckMs;
}
double vtkSortLastCompositor::GetLoadTime() const
{
  return this->Internal->Stats.LoadMs;
}
double vtkSortLastCompositor::GetEncodeTime() const
{
  return this->Internal->Stats.EncodeMs;
}
double vtkSortLastCompositor::GetCommunicateTime() const
{
  return this->Internal->Stats.CommunicateMs;
}
double vtkSortLastCompositor::GetMergeTime() const
{
  return this->Internal->Stats.MergeMs;
}
double vtkSortLastCompositor::GetStoreTime() const
{
  return this->Internal->Stats.StoreMs;
}

void vtkSortLastCompositor::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Controller: " << this->Controller << "\n";
  static const char* names[] = { "PAIRWISE_TREE", "BINARY_SWAP", "DYNAMIC_PAIRING", "DIRECT_SEND" };
  os << indent << "Algorithm: " << names[this->Algorithm] << "\n";
  os << indent << "Sparse: " << (this->Sparse ? "on" : "off") << "\n";
  os << indent << "BoundedResult: " << (this->BoundedResult ? "on" : "off") << "\n";
  os << indent << "BackgroundColor: " << int(this->BackgroundColor[0]) << " "
     << int(this->BackgroundColor[1]) << " " << int(this->BackgroundColor[2]) << " "
     << int(this->BackgroundColor[3]) << "\n";
  os << indent << "BytesSent: " << this->BytesSent << "\n";
  os << indent << "BytesReceived: " << this->BytesReceived << "\n";
  os << indent << "MessagesSent: " << this->MessagesSent << "\n";
  os << indent << "MessagesReceived: " << this->MessagesReceived << "\n";
  os << indent << "CompositeTime: " << this->CompositeTime << " ms\n";
}

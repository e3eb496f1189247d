#include "vtkSortLastCompositor.h"

#include "vtkCommunicator.h"
#include "vtkMPICommunicator.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"

#include "slCompositor.h"

#include <limits>

namespace
{

// sortlast::Communicator over a vtkMultiProcessController (null: one rank).
class ControllerCommunicator : public sortlast::Communicator
{
public:
  explicit ControllerCommunicator(vtkMultiProcessController* c)
    : Controller(c)
    , MPI(c ? vtkMPICommunicator::SafeDownCast(c->GetCommunicator()) : nullptr)
  {
  }

  int Rank() const override { return this->Controller ? this->Controller->GetLocalProcessId() : 0; }
  int Size() const override
  {
    return this->Controller ? this->Controller->GetNumberOfProcesses() : 1;
  }

  bool Send(const void* data, std::size_t bytes, int dest, int tag) override
  {
    if (!this->Controller || bytes > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    {
      return false;
    }
    static const char none = 0;
    const char* p = bytes ? static_cast<const char*>(data) : &none;
    return this->Controller->Send(p, static_cast<vtkIdType>(bytes), dest,
             vtkSortLastCompositor::TAG_BASE + tag) != 0;
  }

  bool Receive(void* data, std::size_t capacity, int source, int tag, std::size_t* received,
    int* from) override
  {
    if (!this->Controller || capacity > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    {
      return false;
    }
    char none = 0;
    char* p = capacity ? static_cast<char*>(data) : &none;
    const int src = source == AnySource ? vtkMultiProcessController::ANY_SOURCE : source;
    if (!this->Controller->Receive(
          p, static_cast<vtkIdType>(capacity), src, vtkSortLastCompositor::TAG_BASE + tag))
    {
      return false;
    }
    if (received)
    {
      *received = static_cast<std::size_t>(this->Controller->GetCount());
    }
    if (from)
    {
      *from = source; // the controller does not expose the sender of ANY_SOURCE: -1
    }
    return true;
  }

  bool SendReceive(const void* sendData, std::size_t sendBytes, int dest, int sendTag,
    void* recvData, std::size_t capacity, int source, int recvTag, std::size_t* received) override
  {
    if (!this->Controller || sendBytes > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    {
      return false;
    }
    if (this->MPI)
    {
      static const char none = 0;
      const char* p = sendBytes ? static_cast<const char*>(sendData) : &none;
      vtkMPICommunicator::Request request;
      if (!this->MPI->NoBlockSend(p, static_cast<int>(sendBytes), dest,
            vtkSortLastCompositor::TAG_BASE + sendTag, request))
      {
        return false;
      }
      const bool ok = this->Receive(recvData, capacity, source, recvTag, received, nullptr);
      request.Wait();
      return ok;
    }
    // Generic communicator: order by rank so a pair never sends at once.
    if (this->Rank() < dest)
    {
      return this->Send(sendData, sendBytes, dest, sendTag) &&
        this->Receive(recvData, capacity, source, recvTag, received, nullptr);
    }
    return this->Receive(recvData, capacity, source, recvTag, received, nullptr) &&
      this->Send(sendData, sendBytes, dest, sendTag);
  }

private:
  vtkMultiProcessController* Controller;
  vtkMPICommunicator* MPI;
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
  ControllerCommunicator comm(single ? nullptr : this->Controller);
  sortlast::CompositeOptions options;
  options.Sparse = this->Sparse;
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
  os << indent << "BackgroundColor: " << int(this->BackgroundColor[0]) << " "
     << int(this->BackgroundColor[1]) << " " << int(this->BackgroundColor[2]) << " "
     << int(this->BackgroundColor[3]) << "\n";
  os << indent << "BytesSent: " << this->BytesSent << "\n";
  os << indent << "BytesReceived: " << this->BytesReceived << "\n";
  os << indent << "MessagesSent: " << this->MessagesSent << "\n";
  os << indent << "MessagesReceived: " << this->MessagesReceived << "\n";
  os << indent << "CompositeTime: " << this->CompositeTime << " ms\n";
}

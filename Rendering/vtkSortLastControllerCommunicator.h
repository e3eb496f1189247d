/**
 * @class   vtkSortLastControllerCommunicator
 * @brief   sortlast::Communicator over a vtkMultiProcessController
 *
 * The message passing the rendering cores need (slCommunicator.h), carried by
 * a VTK controller: core tag t goes out as vtkSortLastCompositor::TAG_BASE + t.
 * With a vtkMPICommunicator, SendReceive posts a non-blocking send before
 * its receive; with any other communicator the lower rank sends first. A
 * null controller is one rank. Used by the compositor (core tags 0..15) and
 * by the pass's load balancing (core tags 32..35). Not a vtkObject: made on
 * the stack per frame.
 */
#ifndef vtkSortLastControllerCommunicator_h
#define vtkSortLastControllerCommunicator_h

#include "vtkMPICommunicator.h"
#include "vtkMultiProcessController.h"
#include "vtkSortLastCompositor.h"

#include "slCommunicator.h"

#include <limits>

class vtkSortLastControllerCommunicator : public sortlast::Communicator
{
public:
  explicit vtkSortLastControllerCommunicator(vtkMultiProcessController* c)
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

#endif

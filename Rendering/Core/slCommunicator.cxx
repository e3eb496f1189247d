#include "slCommunicator.h"

#include <cstring>
#include <thread>

namespace sortlast
{

class ThreadCommunicatorGroup::ThreadRank : public Communicator
{
public:
  ThreadRank(ThreadCommunicatorGroup* group, int rank)
    : Group(group)
    , Id(rank)
  {
  }
  int Rank() const override { return this->Id; }
  int Size() const override { return this->Group->Size(); }

  std::shared_ptr<Message> Post(const void* data, std::size_t bytes, int dest, int tag)
  {
    if (dest < 0 || dest >= this->Size())
    {
      return nullptr;
    }
    auto m = std::make_shared<Message>();
    m->Source = this->Id;
    m->Tag = tag;
    m->Data.resize(bytes);
    if (bytes)
    {
      std::memcpy(m->Data.data(), data, bytes);
    }
    Mailbox& box = *this->Group->Boxes[static_cast<std::size_t>(dest)];
    {
      std::lock_guard<std::mutex> lock(box.Mutex);
      box.Queue.push_back(m);
    }
    box.Arrived.notify_all();
    return m;
  }

  void WaitTaken(const std::shared_ptr<Message>& m, int dest)
  {
    if (!this->Group->Synchronous)
    {
      return;
    }
    Mailbox& box = *this->Group->Boxes[static_cast<std::size_t>(dest)];
    std::unique_lock<std::mutex> lock(box.Mutex);
    box.Taken.wait(lock, [&] { return m->Taken; });
  }

  bool Send(const void* data, std::size_t bytes, int dest, int tag) override
  {
    auto m = this->Post(data, bytes, dest, tag);
    if (!m)
    {
      return false;
    }
    this->WaitTaken(m, dest);
    return true;
  }

  bool Receive(void* data, std::size_t capacity, int source, int tag, std::size_t* received,
    int* from) override
  {
    Mailbox& box = *this->Group->Boxes[static_cast<std::size_t>(this->Id)];
    std::shared_ptr<Message> m;
    {
      std::unique_lock<std::mutex> lock(box.Mutex);
      for (;;)
      {
        for (auto it = box.Queue.begin(); it != box.Queue.end(); ++it)
        {
          if ((*it)->Tag == tag && (source == AnySource || (*it)->Source == source))
          {
            m = *it;
            box.Queue.erase(it);
            break;
          }
        }
        if (m)
        {
          break;
        }
        box.Arrived.wait(lock);
      }
      m->Taken = true;
    }
    box.Taken.notify_all();
    if (m->Data.size() > capacity)
    {
      return false;
    }
    if (!m->Data.empty())
    {
      std::memcpy(data, m->Data.data(), m->Data.size());
    }
    if (received)
    {
      *received = m->Data.size();
    }
    if (from)
    {
      *from = m->Source;
    }
    return true;
  }

  bool Probe(int source, int tag) override
  {
    Mailbox& box = *this->Group->Boxes[static_cast<std::size_t>(this->Id)];
    std::lock_guard<std::mutex> lock(box.Mutex);
    for (const auto& m : box.Queue)
    {
      if (m->Tag == tag && (source == AnySource || m->Source == source))
      {
        return true;
      }
    }
    return false;
  }

  bool SendReceive(const void* sendData, std::size_t sendBytes, int dest, int sendTag,
    void* recvData, std::size_t capacity, int source, int recvTag, std::size_t* received) override
  {
    auto m = this->Post(sendData, sendBytes, dest, sendTag);
    if (!m)
    {
      return false;
    }
    const bool ok = this->Receive(recvData, capacity, source, recvTag, received, nullptr);
    this->WaitTaken(m, dest);
    return ok;
  }

private:
  ThreadCommunicatorGroup* Group;
  int Id;
};

ThreadCommunicatorGroup::ThreadCommunicatorGroup(int size, bool synchronousSends)
  : Synchronous(synchronousSends)
{
  if (size < 1)
  {
    size = 1;
  }
  for (int r = 0; r < size; ++r)
  {
    this->Boxes.push_back(std::make_unique<Mailbox>());
  }
  for (int r = 0; r < size; ++r)
  {
    this->Ranks.push_back(std::make_unique<ThreadRank>(this, r));
  }
}

ThreadCommunicatorGroup::~ThreadCommunicatorGroup() = default;

Communicator& ThreadCommunicatorGroup::Get(int rank)
{
  return *this->Ranks[static_cast<std::size_t>(rank)];
}

void ThreadCommunicatorGroup::Run(const std::function<void(Communicator&)>& body)
{
  std::vector<std::thread> threads;
  for (int r = 1; r < this->Size(); ++r)
  {
    threads.emplace_back([this, r, &body] { body(this->Get(r)); });
  }
  body(this->Get(0));
  for (auto& t : threads)
  {
    t.join();
  }
}

std::size_t ThreadCommunicatorGroup::PendingMessages()
{
  std::size_t n = 0;
  for (auto& b : this->Boxes)
  {
    std::lock_guard<std::mutex> lock(b->Mutex);
    n += b->Queue.size();
  }
  return n;
}

} // namespace sortlast

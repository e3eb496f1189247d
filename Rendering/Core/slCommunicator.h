// SortLast rendering core: the message passing the compositors need, and an
// in-process implementation of it (P "ranks" as threads) for tests.
//
// A Communicator is the small subset of MPI the compositing algorithms use:
// rank, size, blocking point-to-point byte messages with tags, a receive from
// any source (for dynamic pairing), and a paired send+receive that cannot
// deadlock when two ranks exchange with each other. No barriers, no
// collectives: algorithms build what they need from point-to-point messages.
//
// Semantics follow MPI's standard mode: Send may block until the matching
// receive is posted (so two ranks must never Send to each other at the same
// time; use SendReceive), and messages between one pair of ranks with one tag
// arrive in the order sent.
//
// Tags here are small non-negative numbers (the compositors use 0..15); an
// implementation maps them onto its own tag range (vtkSortLastCompositor adds
// a base, see its header).
//
// Not here: MPI, VTK, anything with global state. ThreadCommunicatorGroup is
// for tests and benchmarks inside one process.
#ifndef slCommunicator_h
#define slCommunicator_h

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace sortlast
{

class Communicator
{
public:
  static constexpr int AnySource = -1;

  virtual ~Communicator() = default;
  virtual int Rank() const = 0;
  virtual int Size() const = 0;

  /// Blocking send of `bytes` bytes (0 allowed) to `dest`. False on error.
  virtual bool Send(const void* data, std::size_t bytes, int dest, int tag) = 0;

  /// Blocking receive of the next message with `tag` from `source` (or
  /// AnySource) into `data`, which holds `capacity` bytes. On success sets
  /// *received to the message size and *from to the sender (either may be
  /// null). False on error, including a message longer than `capacity`.
  virtual bool Receive(
    void* data, std::size_t capacity, int source, int tag, std::size_t* received, int* from) = 0;

  /// Sends to `dest` and receives from `source` at the same time (either
  /// order of arrival works; safe when dest == source exchange with us).
  virtual bool SendReceive(const void* sendData, std::size_t sendBytes, int dest, int sendTag,
    void* recvData, std::size_t capacity, int source, int recvTag, std::size_t* received) = 0;

  /// Non-blocking: true when a message with `tag` from `source` (or
  /// AnySource) has arrived and waits to be received. Optional: this default
  /// says false, so a caller that uses it only to look ahead (dynamic
  /// pairing's root, to see every rank that is ready) still works.
  virtual bool Probe(int source, int tag)
  {
    (void)source;
    (void)tag;
    return false;
  }
};

/// P ranks inside one process: each rank is driven by its own thread and
/// talks through shared mailboxes. Sends copy the message; with
/// `synchronousSends` a Send also waits until the receiver has taken it
/// (like MPI's rendezvous for large messages), so a protocol that would
/// deadlock over MPI deadlocks here too instead of passing by luck.
class ThreadCommunicatorGroup
{
public:
  explicit ThreadCommunicatorGroup(int size, bool synchronousSends = true);
  ~ThreadCommunicatorGroup();
  ThreadCommunicatorGroup(const ThreadCommunicatorGroup&) = delete;
  ThreadCommunicatorGroup& operator=(const ThreadCommunicatorGroup&) = delete;

  int Size() const { return static_cast<int>(this->Ranks.size()); }
  Communicator& Get(int rank);

  /// Runs body(rank's communicator) on Size() threads and joins them.
  void Run(const std::function<void(Communicator&)>& body);

  /// Messages still queued (sent but never received) over all ranks: a
  /// correct protocol leaves 0 behind at the end of every frame.
  std::size_t PendingMessages();

  struct Message
  {
    int Source;
    int Tag;
    std::vector<std::uint8_t> Data;
    bool Taken = false;
  };
  struct Mailbox
  {
    std::mutex Mutex;
    std::condition_variable Arrived;
    std::condition_variable Taken;
    std::deque<std::shared_ptr<Message>> Queue;
  };

private:
  class ThreadRank;
  std::vector<std::unique_ptr<Mailbox>> Boxes;
  std::vector<std::unique_ptr<ThreadRank>> Ranks;
  bool Synchronous;
};

} // namespace sortlast

#endif

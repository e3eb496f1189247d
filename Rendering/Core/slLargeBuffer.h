// SortLast rendering core: where large, long-lived per-frame arrays live.
//
// LargeVector<T> is a std::vector<T> whose storage comes from
// LargeBufferAllocate:
//   - below LargeBufferHugeThreshold (2 MiB): operator new, 64-byte aligned
//     (a cache line; the vector loops' 64-byte loads never split one there);
//   - from 2 MiB on (Linux): its own anonymous mapping, 2 MiB aligned and
//     rounded up to a multiple of 2 MiB, advised MADV_HUGEPAGE before it is
//     first touched, so the kernel backs it with transparent huge pages where
//     it can (THP "madvise" mode: only advised memory gets them; "never":
//     the advice is ignored, same behaviour as plain pages). Elsewhere: the
//     small path.
// Why: the rasterizer's per-vertex arrays (RasterVertices, ~50 MB for the
// benchmark's 2.15M-triangle isosurface) are gathered by triangle index every
// frame: with 4 KiB pages nearly every gather is a TLB miss and, in this VM,
// a two-dimensional page walk. In glibc's own mmap chunks (the default for
// such sizes) they are never 2 MiB aligned and never advised, so they got no
// huge page (AnonHugePages 0 kB). Measured, isosurface at 1 thread, paired
// frames in one process (Benchmarks/results/rasterizer.md): ~2 % less CPU.
// The frame-to-frame and process-to-process swings of 30-100 % seen on this
// machine are NOT this (they hit unrelated calibration loops at the same
// moments; see the benchmark notes): this only removes the page-walk share.
//
// The arrays are meant to be sized once and reused across frames (a vector
// keeps its capacity when resized down or to the same size): a fresh large
// allocation costs its page faults (one per 2 MiB with huge pages, else one
// per 4 KiB) and, with THP defrag "madvise", possibly a compaction, once.
//
// Does not: zero memory itself (std::vector value-initializes what it adds),
// lock or pre-fault pages, fall back silently when a mapping fails (throws
// std::bad_alloc like operator new), or apply to anything but the arrays
// declared as LargeVector.
#ifndef slLargeBuffer_h
#define slLargeBuffer_h

#include <cstddef>
#include <new>
#include <vector>

namespace sortlast
{

/// Alignment of every LargeBufferAllocate block.
constexpr std::size_t LargeBufferAlignment = 64;
/// From this many bytes a block gets its own huge-page-advised mapping.
constexpr std::size_t LargeBufferHugeThreshold = std::size_t(2) << 20;
/// Alignment (and size granule) of those mappings.
constexpr std::size_t LargeBufferHugeAlignment = std::size_t(2) << 20;

/// bytes of storage, LargeBufferAlignment-aligned (see above); 0 bytes gives
/// a valid unique pointer. Throws std::bad_alloc.
void* LargeBufferAllocate(std::size_t bytes);
/// Frees a block of LargeBufferAllocate(bytes) (the same bytes).
void LargeBufferFree(void* p, std::size_t bytes) noexcept;

/// Process-wide counts of the live blocks (for tests and tools).
struct LargeBufferStats
{
  std::size_t Blocks = 0;         // live blocks, both paths
  std::size_t Mappings = 0;       // of those, own mappings (>= threshold, Linux)
  std::size_t MappedBytes = 0;    // their mapped bytes (rounded up to 2 MiB)
  std::size_t MappingsMade = 0;   // mappings created since the process started
};
LargeBufferStats GetLargeBufferStats();

/// True where large blocks are huge-page-advised mappings (Linux).
bool LargeBufferUsesMappings();

template <class T>
struct LargeBufferAllocator
{
  using value_type = T;
  LargeBufferAllocator() noexcept = default;
  template <class U>
  LargeBufferAllocator(const LargeBufferAllocator<U>&) noexcept
  {
  }
  T* allocate(std::size_t n)
  {
    static_assert(alignof(T) <= LargeBufferAlignment, "over-aligned type");
    if (n > static_cast<std::size_t>(-1) / sizeof(T))
    {
      throw std::bad_alloc();
    }
    return static_cast<T*>(LargeBufferAllocate(n * sizeof(T)));
  }
  void deallocate(T* p, std::size_t n) noexcept { LargeBufferFree(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const LargeBufferAllocator<U>&) const noexcept
  {
    return true;
  }
  template <class U>
  bool operator!=(const LargeBufferAllocator<U>&) const noexcept
  {
    return false;
  }
};

template <class T>
using LargeVector = std::vector<T, LargeBufferAllocator<T>>;

} // namespace sortlast

#endif

#include "slLargeBuffer.h"

#include <atomic>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#define SL_LARGE_MMAP 1
#else
#define SL_LARGE_MMAP 0
#endif

namespace sortlast
{
namespace
{
std::atomic<std::size_t> LiveBlocks(0), LiveMappings(0), LiveMappedBytes(0), MadeMappings(0);

std::size_t MappedSize(std::size_t bytes)
{
  return (bytes + LargeBufferHugeAlignment - 1) / LargeBufferHugeAlignment * LargeBufferHugeAlignment;
}

#if SL_LARGE_MMAP
void* MapHuge(std::size_t bytes)
{
  const std::size_t len = MappedSize(bytes);
  if (len < bytes || len + LargeBufferHugeAlignment < len)
  {
    throw std::bad_alloc();
  }
  // map one granule more, then unmap what lies before the first 2 MiB
  // boundary and after the block: a 2 MiB aligned mapping of len bytes
  const std::size_t over = len + LargeBufferHugeAlignment;
  void* raw = mmap(nullptr, over, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED)
  {
    throw std::bad_alloc();
  }
  const std::uintptr_t r = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t a = (r + LargeBufferHugeAlignment - 1) & ~std::uintptr_t(LargeBufferHugeAlignment - 1);
  if (a > r)
  {
    munmap(raw, a - r);
  }
  const std::uintptr_t end = r + over, used = a + len;
  if (end > used)
  {
    munmap(reinterpret_cast<void*>(used), end - used);
  }
  void* p = reinterpret_cast<void*>(a);
#ifdef MADV_HUGEPAGE
  madvise(p, len, MADV_HUGEPAGE); // advice: without THP it changes nothing
#endif
  return p;
}
#endif
} // namespace

bool LargeBufferUsesMappings()
{
  return SL_LARGE_MMAP != 0;
}

void* LargeBufferAllocate(std::size_t bytes)
{
  void* p = nullptr;
#if SL_LARGE_MMAP
  if (bytes >= LargeBufferHugeThreshold)
  {
    p = MapHuge(bytes);
    LiveMappings.fetch_add(1, std::memory_order_relaxed);
    LiveMappedBytes.fetch_add(MappedSize(bytes), std::memory_order_relaxed);
    MadeMappings.fetch_add(1, std::memory_order_relaxed);
  }
  else
#endif
  {
    p = ::operator new(bytes, std::align_val_t(LargeBufferAlignment));
  }
  LiveBlocks.fetch_add(1, std::memory_order_relaxed);
  return p;
}

void LargeBufferFree(void* p, std::size_t bytes) noexcept
{
  if (!p)
  {
    return;
  }
  LiveBlocks.fetch_sub(1, std::memory_order_relaxed);
#if SL_LARGE_MMAP
  if (bytes >= LargeBufferHugeThreshold)
  {
    munmap(p, MappedSize(bytes));
    LiveMappings.fetch_sub(1, std::memory_order_relaxed);
    LiveMappedBytes.fetch_sub(MappedSize(bytes), std::memory_order_relaxed);
    return;
  }
#endif
  ::operator delete(p, std::align_val_t(LargeBufferAlignment));
}

LargeBufferStats GetLargeBufferStats()
{
  LargeBufferStats s;
  s.Blocks = LiveBlocks.load(std::memory_order_relaxed);
  s.Mappings = LiveMappings.load(std::memory_order_relaxed);
  s.MappedBytes = LiveMappedBytes.load(std::memory_order_relaxed);
  s.MappingsMade = MadeMappings.load(std::memory_order_relaxed);
  return s;
}

} // namespace sortlast

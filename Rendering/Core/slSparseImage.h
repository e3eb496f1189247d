// SortLast rendering core: the sort-last-sparse encoding of a span of pixels.
//
// The compositors exchange contiguous spans [begin, end) of a W x H image in
// row-major order (the image's own RGBA8 + float depth arrays). A sparse span is
//
//   SparseHeader (32 bytes)
//   Active keys   : uint64 x header.Active   (the active pixels, in order)
//   Runs          : uint32 pairs x header.Runs: (inactive count, active count)
//
// or, Format SparseOpaque, when every active pixel has alpha 255 (opaque
// rendering): the same with the keys stored as header.Active ordered-depth
// uint32s followed by header.Active RGB triples (7 bytes per pixel, 12.5%
// fewer than 8; the decoder restores alpha 255), or, Format SparseOpaqueNear,
// when besides the active pixels' ordered depth bits (slZMerge.h
// OrderedDepthBits) lie within 2^24 of their minimum `lo` (every depth of the
// span in [0.25, 1), for one; checked per span, so a span whose depths spread
// wider takes SparseOpaque): header.Active 3-byte little-endian offsets
// (bits - lo), header.Active RGB triples, the runs, then lo as a uint32
// (6 bytes per pixel + 4; lossless: the decoder adds lo back). The encoder
// takes it only where it is the smaller of the two (more than 4 active).
//
// (IceT-like runs of inactive/active pixels; the keys come first so that they
// stay 8-byte aligned.) The runs cover exactly header.Pixels pixels. The
// header also carries a conservative bounding rectangle of the active pixels
// of the whole image (pixels outside it are known to be background): the
// encoder scans only inside it and emits the outside as inactive runs without
// reading it, and receivers keep the union of rectangles.
//
// If the sparse form would be larger than the full span (very fragmented
// images) the encoder writes Format Raw instead: header + all keys, so an
// encoded span is never larger than SparseBound(pixels).
//
// Decoding validates every count against the buffer and the span, so a
// malformed or mismatched message is reported (false), never read past.
//
// Not here: messages, ranks.
#ifndef slSparseImage_h
#define slSparseImage_h

#include "slZMerge.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sortlast
{

/// Half-open pixel rectangle [X0, X1) x [Y0, Y1); empty when X0 >= X1 or Y0 >= Y1.
struct PixelRect
{
  int X0 = 0, Y0 = 0, X1 = 0, Y1 = 0;
  bool Empty() const { return this->X0 >= this->X1 || this->Y0 >= this->Y1; }
};

PixelRect UnionRect(const PixelRect& a, const PixelRect& b);

/// Exact bounding rectangle of the active pixels (slZMerge.h DepthIsActive)
/// of a w x h depth image.
PixelRect ActiveRect(const float* depth, int w, int h);

struct SparseHeader
{
  enum : std::uint32_t
  {
    Sparse = 0x53504c31u,       // "1LPS": active pixels as 8-byte keys
    SparseOpaque = 0x4f504c31u, // every active alpha 255: 4-byte depth + 3-byte RGB each
    SparseOpaqueNear = 0x4e504c31u, // and depths within 2^24 ordered steps: 3 + 3 bytes each
    Raw = 0x52504c31u
  };
  std::uint32_t Format;
  std::uint32_t Pixels;
  std::uint32_t Runs;
  std::uint32_t Active;
  std::int32_t X0, Y0, X1, Y1;
};
static_assert(sizeof(SparseHeader) == 32, "SparseHeader layout");

/// Largest encoding of a span of `pixels` pixels, in bytes.
inline std::size_t SparseBound(std::size_t pixels)
{
  return sizeof(SparseHeader) + 8 * pixels;
}

/// Encodes pixels [begin, end) of an image `width` pixels wide (colour RGBA8
/// and depth arrays of the whole image) whose active pixels all lie in `rect`
/// into `out` (resized to at least SparseBound(end - begin) bytes). Active
/// pixels are stored as their slZMerge.h keys. Returns the size in bytes.
/// With `rowMap`, [begin, end) are VIRTUAL pixel indices: virtual row v is
/// real row rowMap[v] (a permutation of the rows; used to interlace spans).
/// The header carries the exact bounding rectangle of the active pixels
/// encoded (also returned in *bounds if given; empty if none).
std::size_t EncodeSparse(const std::uint8_t* color, const float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::int32_t* rowMap = nullptr,
  PixelRect* bounds = nullptr);

/// EncodeSparse, and in the same pass every inactive pixel it scans (those
/// inside `rect`; the others it does not read) becomes canonical
/// (slZMerge.h CanonicalizeBackground with `background`). The encoding's
/// runs, active pixels, rectangle and size are those of EncodeSparse; only a
/// Raw encoding (which carries every pixel's key) then carries the canonical
/// keys of the inactive pixels. For a rank that later canonicalises the same
/// pixels anyway (the root's MergeFinal of a span it sent away): one read of
/// the span instead of two.
std::size_t EncodeSparseCanonicalize(std::uint8_t* color, float* depth, int width,
  std::size_t begin, std::size_t end, const PixelRect& rect, std::vector<PixelKey>& out,
  std::vector<std::uint32_t>& scratchRuns, const std::uint8_t background[4],
  const std::int32_t* rowMap = nullptr, PixelRect* bounds = nullptr);

/// counts[ty * tiles + tx] = the active pixels (DepthIsActive) of tile (tx,
/// ty) of a tiles x tiles grid over a w x h depth image: tile column tx holds
/// x in [tx w / tiles, (tx + 1) w / tiles), rows likewise (tiles may be
/// empty when w or h < tiles). Only pixels inside `rect` are read; the
/// others count as inactive. One read of the depths inside rect.
void ActiveTileCounts(const float* depth, int w, int h, int tiles, const PixelRect& rect,
  std::uint32_t* counts);

/// Grows *bounds by the bounding rectangle of the active pixels among the
/// real pixels [offset, offset + n) of an image `width` wide.
void GrowActiveBounds(const float* depth, int width, std::size_t offset, std::size_t n,
  PixelRect* bounds);

/// Rows [y0, y1) of an image `width` wide, each: first[y] and last[y] = the
/// first active pixel's x and the last one's x + 1 (width and 0 for a row
/// without any), found with depth reads only from both ends; the pixels in
/// between are canonicalised (CanonicalizeBackground); *bounds grows by the
/// rows' active rectangle. The pixels outside [first, last) are inactive and
/// left as they are: read 4 bytes each instead of 8.
void CanonicalizeRowExtents(std::uint8_t* color, float* depth, int width, int y0, int y1,
  const std::uint8_t background[4], std::int32_t* first, std::int32_t* last, PixelRect* bounds);

/// The rest of CanonicalizeRowExtents' rows inside `rect`: per row y of rect
/// with first[y] >= 0 (rows it processed), canonicalises rect's pixels
/// outside [first[y], last[y]).
void CanonicalizeOutsideExtents(std::uint8_t* color, float* depth, int width, const PixelRect& rect,
  const std::uint8_t background[4], const std::int32_t* first, const std::int32_t* last);

/// The vector code these kernels (EncodeSparse, DecodeSparse, ActiveRect)
/// run is chosen by slZMerge.h SetKernelSimd (process-wide; encodings and
/// decoded images are byte-identical at every level).

/// Row order that interlaces an image of h rows for p2 (a power of two) final
/// spans: rows sorted by (bit-reversed (row mod p2), row / p2), so contiguous
/// halves, quarters, ... of the virtual image each take rows from all over
/// the real one (IceT's image interlacing idea, by rows). rowMap[v] = real row.
std::vector<std::int32_t> InterlacedRowMap(int h, int p2);

enum class SparseDecode
{
  Merge,      // z-merge into the destination
  MergeFinal, // z-merge, then inactive destination pixels become the background
  Copy,       // overwrite: active pixels exactly, inactive ones as the background
  // Cull: nothing of the sender's is written; every active destination pixel
  // whose key is >= an incoming pixel's becomes inactive (depth 1.0f, colour
  // left), so what stays active is where the destination beats the sender.
  // For a span whose sender holds its pixels until the end: merged with what
  // the culled span has left, it gives the same as with the whole span.
  Cull
};

/// Decodes the encoding of pixels [begin, end) (virtual ones with `rowMap`,
/// as for EncodeSparse) into an image `width` wide whose whole colour / depth
/// arrays are given. `background` is needed for MergeFinal and Copy. On
/// success *rect (if given) is the sender's rectangle. False (destination
/// partly written) if the data is malformed or its pixel count is not
/// end - begin. With MergeFinal and `canonicalize`, only inactive
/// destination pixels inside that rectangle are canonicalised (the caller
/// knows the others already are). With MergeFinal and `ownActive`, *ownActive
/// grows by the rectangle of the destination's active pixels the
/// canonicalisation meets (under the sender's inactive runs, inside
/// `canonicalize` if given; all the span's pixels for a Raw encoding): with
/// the sender's rectangle that bounds every active pixel of the result.
bool DecodeSparse(const void* data, std::size_t bytes, std::uint8_t* color, float* depth,
  int width, std::size_t begin, std::size_t end, SparseDecode mode, const std::uint8_t* background,
  PixelRect* rect = nullptr, const std::int32_t* rowMap = nullptr,
  const PixelRect* canonicalize = nullptr, PixelRect* ownActive = nullptr);

/// CanonicalizeBackground (slZMerge.h) of the real pixels [offset, offset +
/// n) of an image `width` wide, restricted to `rect` when it is given. With
/// `active`, *active grows by the rectangle of the active pixels met.
void CanonicalizeRange(std::uint8_t* color, float* depth, int width, std::size_t offset,
  std::size_t n, const std::uint8_t background[4], const PixelRect* rect,
  PixelRect* active = nullptr);

} // namespace sortlast

#endif

// Fast PNG decoding for the frames every stage reads. A box's 216 views are decoded by segment, fuse
// (twice: bounds, then integration) and labels; libpng's row-by-row inflate and unfiltering was 63% of
// fuse's CPU and 41% of labels'. The common case (non-interlaced 8-bit gray or RGB, 16-bit gray, which
// is everything our encoder and the depth cameras' datasets write) is inflated whole by libdeflate and
// unfiltered here; anything else is left to OpenCV's decoder.
#pragma once

#include <opencv2/core.hpp>
#include <string_view>

namespace gf {

/// Decodes a whole PNG (`bytes`, its chunks already checked, see ReadImageFile) as OpenCV's
/// imdecode(bytes, imread_flags) would, pixel for pixel, when it is on the fast path: returns false
/// (and leaves `out` alone) for every PNG or flag combination that is not, and for a stream that does
/// not inflate to exactly the image's size, so the caller falls back to OpenCV and its diagnostics.
/// Fast path: no interlace, no palette or tRNS; 8-bit gray read as IMREAD_GRAYSCALE, _ANYDEPTH or
/// _UNCHANGED; 16-bit gray as _ANYDEPTH or _UNCHANGED (CV_16U); 8-bit RGB as IMREAD_COLOR or
/// _UNCHANGED (CV_8UC3, BGR).
bool DecodePngFast(std::string_view bytes, int imread_flags, cv::Mat* out);

}  // namespace gf

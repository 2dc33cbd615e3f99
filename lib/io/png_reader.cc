#include "io/png_reader.h"

#include <libdeflate.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <utility>
#include <vector>

namespace gf {
namespace {

uint32_t Be32(const unsigned char* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

// One per thread: stages decode their frames in parallel, and the allocation is the decoder's state.
struct Decompressor {
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  ~Decompressor() { libdeflate_free_decompressor(d); }
};

uint8_t Paeth(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  return static_cast<uint8_t>(pa <= pb && pa <= pc ? a : pb <= pc ? b : c);
}

// Sub undone on one row: each byte plus the byte kBpp before it. The running sums stay in registers:
// read back from `dst`, every byte waited on the store before it (store-to-load forwarding, about 5
// cycles a byte: 95% of this decoder's time on our own, Sub-filtered, frames).
// A row is whole pixels (below 8 bits a sample, bpp is 1), so rowbytes is a multiple of kBpp.
template <size_t kBpp>
void UnfilterSub(const unsigned char* src, size_t rowbytes, unsigned char* dst) {
  unsigned char sum[kBpp] = {};
  for (size_t i = 0; i + kBpp <= rowbytes; i += kBpp)
    for (size_t c = 0; c < kBpp; ++c) dst[i + c] = sum[c] = static_cast<unsigned char>(sum[c] + src[i + c]);
}

void UnfilterSub(const unsigned char* src, size_t rowbytes, size_t bpp, unsigned char* dst) {
  switch (bpp) {
    case 1: return UnfilterSub<1>(src, rowbytes, dst);
    case 2: return UnfilterSub<2>(src, rowbytes, dst);
    case 3: return UnfilterSub<3>(src, rowbytes, dst);
    case 4: return UnfilterSub<4>(src, rowbytes, dst);
    case 6: return UnfilterSub<6>(src, rowbytes, dst);
    case 8: return UnfilterSub<8>(src, rowbytes, dst);
  }
  for (size_t i = 0; i < bpp && i < rowbytes; ++i) dst[i] = src[i];
  for (size_t i = bpp; i < rowbytes; ++i) dst[i] = static_cast<unsigned char>(src[i] + dst[i - bpp]);
}

// PNG's five row filters undone (PNG spec, section 9), `raw` rows (a filter byte, then `rowbytes`) into
// `out`'s contiguous rows. False for an unknown filter type.
bool Unfilter(const unsigned char* raw, int rows, size_t rowbytes, size_t bpp, unsigned char* out) {
  const std::vector<unsigned char> zero_row(rowbytes, 0);  // the row above the first
  for (int y = 0; y < rows; ++y) {
    const unsigned char filter = raw[y * (rowbytes + 1)];
    const unsigned char* src = raw + y * (rowbytes + 1) + 1;
    const unsigned char* prev = y ? out + (y - 1) * rowbytes : zero_row.data();
    unsigned char* dst = out + y * rowbytes;
    switch (filter) {
      case 0: std::memcpy(dst, src, rowbytes); break;
      case 1: UnfilterSub(src, rowbytes, bpp, dst); break;
      case 2:
        for (size_t i = 0; i < rowbytes; ++i) dst[i] = static_cast<unsigned char>(src[i] + prev[i]);
        break;
      case 3:
        for (size_t i = 0; i < bpp && i < rowbytes; ++i) dst[i] = static_cast<unsigned char>(src[i] + (prev[i] >> 1));
        for (size_t i = bpp; i < rowbytes; ++i)
          dst[i] = static_cast<unsigned char>(src[i] + ((int(dst[i - bpp]) + int(prev[i])) >> 1));
        break;
      case 4:
        for (size_t i = 0; i < bpp && i < rowbytes; ++i) dst[i] = static_cast<unsigned char>(src[i] + prev[i]);
        for (size_t i = bpp; i < rowbytes; ++i)
          dst[i] = static_cast<unsigned char>(src[i] + Paeth(dst[i - bpp], prev[i], prev[i - bpp]));
        break;
      default: return false;
    }
  }
  return true;
}

}  // namespace

bool DecodePngFast(std::string_view bytes, int imread_flags, cv::Mat* out) {
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  if (bytes.size() < 8 + 25) return false;
  // IHDR, always the first chunk (ReadImageFile's chunk check has made sure).
  if (Be32(p + 8) != 13 || std::memcmp(p + 12, "IHDR", 4) != 0) return false;
  const uint32_t width = Be32(p + 16), height = Be32(p + 20);
  const int depth = p[24], color = p[25], compression = p[26], filter = p[27], interlace = p[28];
  if (compression != 0 || filter != 0 || interlace != 0) return false;
  if (width == 0 || height == 0 || width > (1u << 16) || height > (1u << 16)) return false;
  int channels = 0, type = 0;
  const bool gray_ok = imread_flags == cv::IMREAD_GRAYSCALE || imread_flags == cv::IMREAD_ANYDEPTH ||
                       imread_flags == cv::IMREAD_UNCHANGED;
  if (color == 0 && depth == 8 && gray_ok) {
    channels = 1, type = CV_8UC1;
  } else if (color == 0 && depth == 16 && (imread_flags == cv::IMREAD_ANYDEPTH || imread_flags == cv::IMREAD_UNCHANGED)) {
    channels = 1, type = CV_16UC1;
  } else if (color == 2 && depth == 8 && (imread_flags == cv::IMREAD_COLOR || imread_flags == cv::IMREAD_UNCHANGED)) {
    channels = 3, type = CV_8UC3;
  } else {
    return false;
  }
  // The IDAT chunks, in order; any chunk that changes how pixels decode (a palette, transparency) is
  // OpenCV's to handle.
  std::vector<unsigned char> joined;
  const unsigned char* idat = nullptr;
  size_t idat_size = 0, idat_chunks = 0;
  for (size_t at = 8; at + 12 <= bytes.size();) {
    const uint32_t length = Be32(p + at);
    if (size_t(length) > bytes.size() - at - 12) return false;
    const unsigned char* type_tag = p + at + 4;
    const unsigned char* data = p + at + 8;
    if (std::memcmp(type_tag, "PLTE", 4) == 0 || std::memcmp(type_tag, "tRNS", 4) == 0) return false;
    if (std::memcmp(type_tag, "IDAT", 4) == 0) {
      if (++idat_chunks == 2) joined.assign(idat, idat + idat_size);
      if (idat_chunks >= 2) joined.insert(joined.end(), data, data + length);
      idat = data;
      idat_size = idat_chunks == 1 ? length : joined.size();
    }
    if (std::memcmp(type_tag, "IEND", 4) == 0) break;
    at += 12 + size_t(length);
  }
  if (idat_chunks == 0) return false;
  if (idat_chunks >= 2) idat = joined.data();

  const size_t bytes_per_sample = depth / 8, bpp = channels * bytes_per_sample;
  const size_t rowbytes = size_t(width) * bpp;
  thread_local Decompressor decompressor;
  thread_local std::vector<unsigned char> raw;  // reused: page faults on a fresh buffer cost as much as unfiltering
  raw.resize(size_t(height) * (rowbytes + 1));
  size_t inflated = 0;
  if (!decompressor.d ||
      libdeflate_zlib_decompress(decompressor.d, idat, idat_size, raw.data(), raw.size(), &inflated) !=
          LIBDEFLATE_SUCCESS ||
      inflated != raw.size())
    return false;
  cv::Mat image(int(height), int(width), type);
  if (!Unfilter(raw.data(), int(height), rowbytes, bpp, image.data)) return false;
  if (type == CV_16UC1) {  // PNG is big-endian
    auto* v = reinterpret_cast<uint16_t*>(image.data);
    for (size_t i = 0, n = size_t(width) * height; i < n; ++i) v[i] = static_cast<uint16_t>((v[i] << 8) | (v[i] >> 8));
  } else if (type == CV_8UC3) {  // RGB to OpenCV's BGR
    unsigned char* v = image.data;
    for (size_t i = 0, n = size_t(width) * height; i < n; ++i) std::swap(v[3 * i], v[3 * i + 2]);
  }
  *out = std::move(image);
  return true;
}

}  // namespace gf

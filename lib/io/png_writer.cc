#include "io/png_writer.h"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

// The encoder writes what libpng with zlib level 1, Z_RLE and the Sub filter wrote (the same filtered
// bytes, the same choice of literals and distance-1 runs, dynamic Huffman codes per block), without
// zlib's general machinery: the frames are mostly runs (background zeros, flat table), which are found
// eight bytes at a time here and cost one symbol each; zlib walks them byte by byte. Pixels are
// unchanged; the bytes of the file are not libpng's (other block boundaries and codes).

namespace gf {
namespace {

// ---------------------------------------------------------------- bit output

class BitWriter {
 public:
  explicit BitWriter(std::string* out) : out_(out), pos_(out->size()) {}
  ~BitWriter() { out_->resize(pos_); }
  // Room for `bytes` more bytes of output (each Put needs at most 4).
  void Reserve(size_t bytes) {
    if (out_->size() < pos_ + bytes + 8) out_->resize(std::max(2 * out_->size(), pos_ + bytes + 8));
  }
  // `n` <= 32 bits of `bits`, least significant first (deflate's bit order).
  void Put(uint32_t bits, int n) {
    acc_ |= static_cast<uint64_t>(bits) << count_;
    count_ += n;
    if (count_ >= 32) {
      const uint32_t w = static_cast<uint32_t>(acc_);
      const unsigned char b[4] = {static_cast<unsigned char>(w), static_cast<unsigned char>(w >> 8),
                                  static_cast<unsigned char>(w >> 16), static_cast<unsigned char>(w >> 24)};
      std::memcpy(&(*out_)[pos_], b, 4);
      pos_ += 4;
      acc_ >>= 32;
      count_ -= 32;
    }
  }
  // Pads to a byte boundary and flushes.
  void Flush() {
    Reserve(8);
    while (count_ > 0) {
      (*out_)[pos_++] = static_cast<char>(acc_ & 0xff);
      acc_ >>= 8;
      count_ -= 8;
    }
    acc_ = 0;
    count_ = 0;
  }

 private:
  std::string* out_;
  size_t pos_;
  uint64_t acc_ = 0;
  int count_ = 0;
};

// ---------------------------------------------------------------- Huffman codes

// Code lengths (<= max_bits) of a Huffman code for `freq`; symbols of frequency 0 get length 0. At
// least two symbols always get a code (deflate decoders want a complete code).
std::vector<uint8_t> CodeLengths(const std::vector<uint32_t>& freq, int max_bits) {
  const int n = static_cast<int>(freq.size());
  std::vector<uint8_t> len(n, 0);
  std::vector<std::pair<uint32_t, int>> used;  // (frequency, symbol)
  for (int s = 0; s < n; ++s)
    if (freq[s]) used.emplace_back(freq[s], s);
  for (int s = 0; used.size() < 2; ++s)
    if (!freq[s]) used.emplace_back(1, s);
  std::sort(used.begin(), used.end());
  const int m = static_cast<int>(used.size());
  // Moffat and Katajainen's in-place minimum-redundancy code: A holds sorted weights, then parents,
  // then depths.
  std::vector<uint32_t> A(m);
  for (int i = 0; i < m; ++i) A[i] = used[i].first;
  A[0] += A[1];
  int root = 0, leaf = 2;
  for (int next = 1; next < m - 1; ++next) {
    if (leaf >= m || A[root] < A[leaf]) {
      A[next] = A[root];
      A[root++] = next;
    } else {
      A[next] = A[leaf++];
    }
    if (leaf >= m || (root < next && A[root] < A[leaf])) {
      A[next] += A[root];
      A[root++] = next;
    } else {
      A[next] += A[leaf++];
    }
  }
  A[m - 2] = 0;
  for (int next = m - 3; next >= 0; --next) A[next] = A[A[next]] + 1;
  int avail = 1, used_n = 0, depth = 0;
  root = m - 2;
  int next = m - 1;
  while (avail > 0) {
    while (root >= 0 && static_cast<int>(A[root]) == depth) {
      ++used_n;
      --root;
    }
    while (avail > used_n) {
      A[next--] = depth;
      --avail;
    }
    avail = 2 * used_n;
    ++depth;
    used_n = 0;
  }
  // A[i] is now the length of the i-th least frequent symbol (non-increasing in i). Limit to max_bits
  // (as zlib and miniz do): clamp, then lengthen the shortest codes below the limit until the Kraft
  // sum is exactly 1 again.
  std::vector<int> count(std::max<int>(max_bits, 32) + 1, 0);
  for (int i = 0; i < m; ++i) ++count[std::min<int>(A[i], max_bits)];
  uint64_t kraft = 0;
  for (int b = 1; b <= max_bits; ++b) kraft += static_cast<uint64_t>(count[b]) << (max_bits - b);
  while (kraft > (uint64_t{1} << max_bits)) {
    --count[max_bits];
    for (int b = max_bits - 1; b > 0; --b)
      if (count[b]) {
        --count[b];
        count[b + 1] += 2;
        break;
      }
    --kraft;
  }
  // Longest codes to the least frequent symbols.
  int i = 0;
  for (int b = max_bits; b >= 1; --b)
    for (int k = 0; k < count[b]; ++k) len[used[i++].second] = static_cast<uint8_t>(b);
  return len;
}

// Canonical codes (RFC 1951 3.2.2), bit-reversed for LSB-first output.
std::vector<uint16_t> Codes(const std::vector<uint8_t>& len) {
  int bl_count[16] = {0};
  for (uint8_t l : len) ++bl_count[l];
  bl_count[0] = 0;
  int next[16] = {0};
  int code = 0;
  for (int b = 1; b < 16; ++b) {
    code = (code + bl_count[b - 1]) << 1;
    next[b] = code;
  }
  std::vector<uint16_t> out(len.size(), 0);
  for (size_t s = 0; s < len.size(); ++s) {
    const int l = len[s];
    if (!l) continue;
    int c = next[l]++, r = 0;
    for (int k = 0; k < l; ++k) r = (r << 1) | ((c >> k) & 1);
    out[s] = static_cast<uint16_t>(r);
  }
  return out;
}

// ---------------------------------------------------------------- deflate (literals and distance-1 runs)

// Length symbols 257..285 for match lengths 3..258: symbol, extra bits, extra value.
struct LengthCode {
  uint16_t symbol;
  uint8_t extra_bits;
  uint8_t extra;
};
const std::array<LengthCode, 259>& LengthTable() {
  static const std::array<LengthCode, 259> table = [] {
    static const int base[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
    static const int bits[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
    std::array<LengthCode, 259> t{};
    for (int c = 0; c < 29; ++c)
      for (int l = base[c]; l < base[c] + (1 << bits[c]) && l <= 258; ++l)
        if (c == 28 || l != 258) t[l] = {static_cast<uint16_t>(257 + c), static_cast<uint8_t>(bits[c]),
                                          static_cast<uint8_t>(l - base[c])};
    return t;
  }();
  return table;
}

constexpr int kMinRun = 3, kMaxRun = 258;
// Tokens of a block: a literal byte (< 256) or a run of the previous byte (256 + length).
constexpr size_t kBlockTokens = size_t{1} << 16;

// One block of `n` tokens whose literal/length symbols occur `lit_freq` times (286 entries).
void WriteBlock(const uint16_t* tokens, size_t n, std::vector<uint32_t> lit_freq, bool last, BitWriter* bw) {
  const auto& lt = LengthTable();
  lit_freq[256] = 1;  // end of block
  const std::vector<uint8_t> lit_len = CodeLengths(lit_freq, 15);
  const std::vector<uint16_t> lit_code = Codes(lit_len);
  // Distance 1 only: distance codes 0 and 1 of one bit each (a complete code; 1 is never used).
  int hlit = 286;
  while (hlit > 257 && !lit_len[hlit - 1]) --hlit;
  const int hdist = 2;
  // Code lengths as code-length symbols 0..15, with 17/18 for runs of zeros.
  std::vector<uint8_t> lengths(lit_len.begin(), lit_len.begin() + hlit);
  lengths.push_back(1);
  lengths.push_back(1);
  std::vector<std::pair<uint8_t, uint8_t>> cl_tokens;  // (symbol, extra value)
  for (size_t i = 0; i < lengths.size();) {
    if (lengths[i] == 0) {
      size_t j = i;
      while (j < lengths.size() && lengths[j] == 0 && j - i < 138) ++j;
      const size_t run = j - i;
      if (run >= 11) {
        cl_tokens.emplace_back(18, static_cast<uint8_t>(run - 11));
        i = j;
        continue;
      }
      if (run >= 3) {
        cl_tokens.emplace_back(17, static_cast<uint8_t>(run - 3));
        i = j;
        continue;
      }
    }
    cl_tokens.emplace_back(lengths[i], 0);
    ++i;
  }
  std::vector<uint32_t> cl_freq(19, 0);
  for (const auto& t : cl_tokens) ++cl_freq[t.first];
  const std::vector<uint8_t> cl_len = CodeLengths(cl_freq, 7);
  const std::vector<uint16_t> cl_code = Codes(cl_len);
  static const int kOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  int hclen = 19;
  while (hclen > 4 && !cl_len[kOrder[hclen - 1]]) --hclen;

  bw->Reserve(4 * (n + cl_tokens.size() + 32));
  bw->Put(last ? 1 : 0, 1);
  bw->Put(2, 2);  // dynamic Huffman codes
  bw->Put(hlit - 257, 5);
  bw->Put(hdist - 1, 5);
  bw->Put(hclen - 4, 4);
  for (int k = 0; k < hclen; ++k) bw->Put(cl_len[kOrder[k]], 3);
  for (const auto& t : cl_tokens) {
    bw->Put(cl_code[t.first], cl_len[t.first]);
    if (t.first == 17) bw->Put(t.second, 3);
    if (t.first == 18) bw->Put(t.second, 7);
  }
  const uint32_t dist_code = 0, dist_len = 1;  // distance 1: code 0, no extra bits
  for (size_t k = 0; k < n; ++k) {
    const uint16_t t = tokens[k];
    if (t < 256) {
      bw->Put(lit_code[t], lit_len[t]);
    } else {
      const LengthCode& c = lt[t - 256];
      bw->Put(lit_code[c.symbol] | (static_cast<uint32_t>(c.extra) << lit_len[c.symbol]),
              lit_len[c.symbol] + c.extra_bits);
      bw->Put(dist_code, dist_len);
    }
  }
  bw->Put(lit_code[256], lit_len[256]);
}

// `data` as a zlib stream of literals and distance-1 runs.
void Deflate(const uint8_t* data, size_t n, std::string* out) {
  out->push_back(0x78);  // deflate, 32 KB window
  out->push_back(0x01);  // fastest level; (0x78 * 256 + 0x01) % 31 == 0
  const auto& lt = LengthTable();
  {
    BitWriter bw(out);
    thread_local std::vector<uint16_t> tokens(kBlockTokens);
    std::vector<uint32_t> lit_freq(286);
    size_t i = 0;
    bool last = false;
    while (!last) {
      std::fill(lit_freq.begin(), lit_freq.end(), 0);
      size_t t = 0;
      while (i < n && t < kBlockTokens) {
        if (i > 0 && data[i] == data[i - 1]) {
          // The run of the previous byte from i, eight bytes at a time.
          const uint8_t b = data[i];
          uint64_t pattern;
          std::memset(&pattern, b, 8);
          size_t j = i;
          const size_t end = std::min(n, i + kMaxRun);
          while (j + 8 <= end) {
            uint64_t w;
            std::memcpy(&w, data + j, 8);
            if (w != pattern) break;
            j += 8;
          }
          while (j < end && data[j] == b) ++j;
          const size_t run = j - i;
          if (run >= kMinRun) {
            tokens[t++] = static_cast<uint16_t>(256 + run);
            ++lit_freq[lt[run].symbol];
            i = j;
            continue;
          }
        }
        ++lit_freq[data[i]];
        tokens[t++] = data[i++];
      }
      last = i >= n;
      WriteBlock(tokens.data(), t, lit_freq, last, &bw);
    }
    bw.Flush();
  }
  // libdeflate's checksums are vectorised; zlib's adler32 alone was 5% of render.
  const uint32_t adler = libdeflate_adler32(1, data, n);
  const char a[4] = {char(adler >> 24), char(adler >> 16), char(adler >> 8), char(adler)};
  out->append(a, 4);
}

// ---------------------------------------------------------------- PNG chunks

void PutU32(std::string* out, uint32_t v) {
  const char b[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
  out->append(b, 4);
}

// A chunk from its type and data, `data` already appended after 8 reserved bytes at `start`.
void FinishChunk(std::string* out, size_t start, const char type[4]) {
  const uint32_t length = static_cast<uint32_t>(out->size() - start - 8);
  for (int k = 0; k < 4; ++k) (*out)[start + k] = static_cast<char>(length >> (24 - 8 * k));
  std::memcpy(&(*out)[start + 4], type, 4);
  PutU32(out, libdeflate_crc32(0, out->data() + start + 4, length + 4));
}

}  // namespace

std::string EncodePngFast(const cv::Mat& image) {
  const int type = image.type();
  if (type != CV_8UC1 && type != CV_8UC3 && type != CV_16UC1) throw Error("PNG: unsupported image type");
  const int w = image.cols, h = image.rows;
  if (w <= 0 || h <= 0) throw Error("PNG: empty image");
  const int bpp = type == CV_8UC1 ? 1 : type == CV_8UC3 ? 3 : 2;
  const size_t row_bytes = static_cast<size_t>(w) * bpp;
  // Filtered scanlines: each row's filter byte (1, Sub), then byte - the byte bpp before it, on the
  // PNG's byte order (RGB, 16-bit big-endian).
  thread_local std::vector<uint8_t> filtered, row;
  filtered.resize(static_cast<size_t>(h) * (row_bytes + 1));
  row.resize(row_bytes);
  for (int y = 0; y < h; ++y) {
    const uint8_t* src = image.ptr<uint8_t>(y);
    const uint8_t* raw = src;
    if (type == CV_8UC3) {
      for (int x = 0; x < w; ++x) {
        row[3 * x] = src[3 * x + 2], row[3 * x + 1] = src[3 * x + 1], row[3 * x + 2] = src[3 * x];
      }
      raw = row.data();
    } else if (type == CV_16UC1) {
      for (int x = 0; x < w; ++x) row[2 * x] = src[2 * x + 1], row[2 * x + 1] = src[2 * x];
      raw = row.data();
    }
    uint8_t* f = &filtered[static_cast<size_t>(y) * (row_bytes + 1)];
    f[0] = 1;
    for (int k = 0; k < bpp; ++k) f[1 + k] = raw[k];
    for (size_t k = bpp; k < row_bytes; ++k) f[1 + k] = static_cast<uint8_t>(raw[k] - raw[k - bpp]);
  }
  std::string out;
  out.reserve(filtered.size() / 4 + 1024);
  out.append("\x89PNG\r\n\x1a\n", 8);
  size_t start = out.size();
  out.append(8, '\0');
  PutU32(&out, static_cast<uint32_t>(w));
  PutU32(&out, static_cast<uint32_t>(h));
  const char ihdr[5] = {static_cast<char>(type == CV_16UC1 ? 16 : 8), static_cast<char>(type == CV_8UC3 ? 2 : 0), 0,
                        0, 0};  // bit depth, colour type (2 RGB, 0 grey), deflate, adaptive filters, no interlace
  out.append(ihdr, 5);
  FinishChunk(&out, start, "IHDR");
  start = out.size();
  out.append(8, '\0');
  Deflate(filtered.data(), filtered.size(), &out);
  FinishChunk(&out, start, "IDAT");
  start = out.size();
  out.append(8, '\0');
  FinishChunk(&out, start, "IEND");
  return out;
}

void WritePngFast(const std::filesystem::path& file, const cv::Mat& image) {
  WriteFileAtomic(file, EncodePngFast(image));
}

void WritePngStaged(const std::filesystem::path& file, const cv::Mat& image) {
  const std::string bytes = EncodePngFast(image);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error(file.string() + ": cannot write PNG");
}

}  // namespace gf

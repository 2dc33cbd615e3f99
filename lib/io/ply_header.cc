#include "io/ply_header.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"

namespace fs = std::filesystem;

namespace gf {

namespace {

// Bytes of one binary value of a PLY scalar type; 0 for an unknown type.
int BinarySize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  return 0;
}

// A declared size as text. Counts are read as doubles (a header may declare 1e56 vertices); casting one
// beyond uint64_t's range to print it was undefined behaviour (found by fuzz_cloud).
std::string ByteCount(double bytes) {
  if (bytes < 1e18) return std::to_string(static_cast<uint64_t>(bytes));
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", bytes);
  return text;
}

// The largest list size a PLY count type holds.
double CountTypeMax(const std::string& type) {
  switch (BinarySize(type)) {
    case 1: return type == "char" || type == "int8" ? 127 : 255;
    case 2: return type == "short" || type == "int16" ? 32767 : 65535;
    default: return 4294967295.0;
  }
}

// Whether a PLY type is one a list's count may have (a whole number).
bool IsCountType(const std::string& type) {
  return BinarySize(type) > 0 && type.find("float") == std::string::npos && type != "double";
}

struct PlyElement {
  std::string name;
  double count = 0;
  std::vector<std::string> list_count_types;  ///< per property: the list's count type, "" for a scalar
  std::vector<int> value_bytes;                ///< per property: a scalar's or a list item's binary size
};

// A header line as a one-line message can show it: bytes outside printable ASCII as \xNN.
std::string Printable(const std::string& text) {
  std::string out;
  for (const unsigned char c : text) {
    if (c >= 0x20 && c < 0x7f) {
      out += char(c);
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
  }
  return out;
}

// An ASCII body's list sizes, entry by entry in the header's order, an entry a line as assimp reads
// them: each must be a whole number its count type holds, and no more than the values left on its line.
// assimp allocates a face's indices by the size as read: a 14-digit size on a clean header took 18 GB
// (fuzz_mesh_ply, 2026-12-24, the seed long_list_size.ply).
void CheckAsciiListSizes(const fs::path& file, std::ifstream& in, const std::vector<PlyElement>& elements) {
  std::string line, value;
  for (const auto& e : elements)
    for (double i = 0; i < e.count; ++i) {
      // assimp does not stop where the lines run out: it parses its last line again as every entry
      // left, and took a 103-digit vertex value for a face's list size (2.8 GB; fuzz_mesh_ply,
      // 2026-12-24, the seed body_ends_early.ply).
      if (!std::getline(in, line))
        throw InputError(file, "ASCII PLY body ends where element '" + e.name + "' entry " + ByteCount(i) +
                                   " should be (truncated file?)");
      std::istringstream values(line);
      std::vector<std::string> tokens;
      while (values >> value) tokens.push_back(value);
      // assimp skips a blank line, this walk would take it for an entry: the two then disagree on which
      // line is a face, and a 98-digit vertex value became a face's list size (11.5 GB; fuzz_mesh_ply,
      // 2026-12-24, the seed blank_body_line.ply). No writer puts one between entries.
      if (tokens.empty())
        throw InputError(file, "ASCII PLY body holds a blank line where element '" + e.name + "' entry " +
                                   ByteCount(i) + " should be");
      size_t next = 0;
      for (const auto& count_type : e.list_count_types) {
        if (next >= tokens.size()) break;
        const std::string& token = tokens[next++];
        if (count_type.empty()) continue;
        char* end = nullptr;
        const double size = std::strtod(token.c_str(), &end);
        const double left = double(tokens.size() - next);
        if (*end != '\0' || !(size >= 0) || size != std::floor(size) || size > CountTypeMax(count_type) || size > left)
          throw InputError(file, "ASCII PLY body holds a list size of '" + Printable(token.substr(0, 24)) + "' (a " +
                                     count_type + ", " + std::to_string(tokens.size() - next) + " values left on its line)");
        next += size_t(size);
      }
    }
}

// A binary body read in blocks: a 2-million-face mesh is walked list by list without a seek each.
class BlockReader {
 public:
  explicit BlockReader(std::ifstream& in) : in_(in), block_(1 << 16) {}
  /// False where the file ends first.
  bool Read(unsigned char* out, size_t n) {
    for (; n > 0; --n) {
      if (at_ == size_ && !Fill()) return false;
      *out++ = block_[at_++];
    }
    return true;
  }
  bool Skip(double n) {
    while (n > 0) {
      if (at_ == size_ && !Fill()) return false;
      const double step = std::min(n, double(size_ - at_));
      at_ += size_t(step);
      n -= step;
    }
    return true;
  }

 private:
  bool Fill() {
    in_.read(reinterpret_cast<char*>(block_.data()), static_cast<std::streamsize>(block_.size()));
    size_ = static_cast<size_t>(in_.gcount());
    at_ = 0;
    return size_ > 0;
  }
  std::ifstream& in_;
  std::vector<unsigned char> block_;
  size_t at_ = 0, size_ = 0;
};

// A binary body's list sizes, entry by entry: each must fit in the bytes left. assimp resizes a list by
// its size as read before it reads the items: a uint size of 2^29 in a 230-byte file took 25 s and 4.2
// GB, 2^32 - 16 needs 34 GB (found reading the reader after the ASCII finding above, now the seed
// binary_list_size.ply). A body that ends before its last entry is refused too, as in ASCII.
void CheckBinaryListSizes(const fs::path& file, std::ifstream& in, const std::vector<PlyElement>& elements,
                          bool big_endian, double body_bytes) {
  BlockReader body(in);
  double at = 0;  // bytes of the body read so far
  const auto ends = [&](const PlyElement& e, double i) {
    return InputError(file, "binary PLY body ends inside element '" + e.name + "' entry " + ByteCount(i) +
                                " (truncated file?)");
  };
  for (const auto& e : elements) {
    const bool has_list =
        std::any_of(e.list_count_types.begin(), e.list_count_types.end(), [](const auto& t) { return !t.empty(); });
    if (!has_list) {
      double entry = 0;
      for (const int bytes : e.value_bytes) entry += bytes;
      if (!body.Skip(entry * e.count)) throw ends(e, std::floor((body_bytes - at) / std::max(entry, 1.0)));
      at += entry * e.count;
      continue;
    }
    for (double i = 0; i < e.count; ++i)
      for (size_t p = 0; p < e.value_bytes.size(); ++p) {
        const std::string& count_type = e.list_count_types[p];
        if (count_type.empty()) {
          if (!body.Skip(e.value_bytes[p])) throw ends(e, i);
          at += e.value_bytes[p];
          continue;
        }
        const int n = BinarySize(count_type);
        unsigned char bytes[4] = {0, 0, 0, 0};
        if (!body.Read(bytes, size_t(n))) throw ends(e, i);
        at += n;
        if (big_endian) std::reverse(bytes, bytes + n);
        uint32_t raw = 0;
        for (int k = n - 1; k >= 0; --k) raw = (raw << 8) | bytes[k];
        double size = raw;
        const bool is_signed = count_type == "char" || count_type == "int8" || count_type == "short" ||
                               count_type == "int16" || count_type == "int" || count_type == "int32";
        if (is_signed && (raw >> (8 * n - 1)) & 1u) size -= std::ldexp(1.0, 8 * n);
        const double left = body_bytes - at;
        if (size < 0 || size * e.value_bytes[p] > left)
          throw InputError(file, "binary PLY body holds a list size of " + ByteCount(std::abs(size)) +
                                     (size < 0 ? " below zero" : "") + " (a " + count_type + ", element '" + e.name +
                                     "' entry " + ByteCount(i) + "), but " + ByteCount(left) + " bytes follow it");
        if (!body.Skip(size * e.value_bytes[p])) throw ends(e, i);
        at += size * e.value_bytes[p];
      }
  }
}

// A NUL byte is never part of an ASCII PLY, and assimp's ASCII reader, given one before a long number,
// took that number for a face's list count and allocated by it: 16.9 GB for a 323-byte file (found by
// fuzz_mesh_ply). Nor is any other control byte but tab and line ends, or a byte past ASCII, part of an
// ASCII body (numbers and spaces): assimp splits values at spaces and tabs only, this check's walk at
// any whitespace, and the two must agree on which value is a list's size. The header check's own
// stream is scanned from the start, in blocks.
void CheckAsciiBytes(const fs::path& file, std::ifstream& in, uint64_t body_start) {
  in.clear();
  in.seekg(0);
  std::string block(1 << 16, '\0');
  for (uint64_t offset = 0; in; offset += static_cast<uint64_t>(in.gcount())) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    const size_t n = static_cast<size_t>(in.gcount());
    const auto* nul = static_cast<const char*>(std::memchr(block.data(), 0, n));
    if (nul)
      throw InputError(file, "ASCII PLY holds a NUL byte at offset " +
                                 std::to_string(offset + static_cast<uint64_t>(nul - block.data())) +
                                 " (not a text file)");
    const size_t first = body_start > offset ? static_cast<size_t>(std::min<uint64_t>(body_start - offset, n)) : 0;
    for (size_t k = first; k < n; ++k) {
      const auto c = static_cast<unsigned char>(block[k]);
      if (c == '\t' || c == '\n' || c == '\r' || (c >= 0x20 && c < 0x7f)) continue;
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", c);
      throw InputError(file, "ASCII PLY body holds the byte " + std::string(hex) + " at offset " +
                                 std::to_string(offset + k) + " (not a number, a space or a line end)");
    }
  }
}

}  // namespace

bool HasPlyMagic(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  return std::getline(in, line) && line.rfind("ply", 0) == 0;
}

void CheckPlyHeader(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::string line;
  if (!std::getline(in, line)) return;
  if (line.rfind("ply", 0) != 0) {
    // assimp takes the magic in any case ("Ply", "PLY") and after blank lines, and then looped for
    // ever on a header without end_header (fuzz_mesh_ply, 2026-12-24; the seeds magic_case.ply and
    // magic_after_blank_line.ply); the format begins with "ply".
    in.clear();
    in.seekg(0);
    uint64_t blanks = 0;
    int c = in.get();
    // NUL bytes too: assimp finds the magic after them (fuzz_mesh_ply, 2026-12-24, the seed
    // magic_after_nul_bytes.ply, which looped for ever as the others did).
    for (; c == '\n' || c == '\r' || c == ' ' || c == '\t' || c == '\0'; c = in.get()) ++blanks;
    std::string magic(1, char(c));
    for (int i = 0; i < 2 && c != EOF; ++i) magic += char(c = in.get());
    const auto lower = [](char ch) { return char(std::tolower(static_cast<unsigned char>(ch))); };
    if (magic.size() == 3 && lower(magic[0]) == 'p' && lower(magic[1]) == 'l' && lower(magic[2]) == 'y') {
      if (blanks > 0)
        throw InputError(file, "its magic 'ply' follows " + std::to_string(blanks) + " blank or NUL bytes; a PLY begins with it");
      throw InputError(file, "its first line is '" + Printable(line.substr(0, 16)) + "', not 'ply'");
    }
    return;
  }
  bool formatted = false, binary = false, big_endian = false, ended = false, after_comment = false;
  double least_bytes = 0;  // what the declared elements need at the least
  double count = 0;        // of the current element
  double entry_bytes = 0;  // the least one entry of the current element takes
  std::set<std::string> element_names;
  std::vector<PlyElement> elements;  // as declared; the last is the current one
  // Each entry takes at least a byte, whatever its properties (assimp loops over them all).
  const auto close_element = [&] { least_bytes += count * std::max(1.0, entry_bytes); };
  // Header lines are short; a "header" longer than this is not one (and assimp would read it all).
  for (int lines = 0; lines < 100000 && std::getline(in, line); ++lines) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string word;
    words >> word;
    const auto refuse = [&](const std::string& what) {
      return InputError(file, "PLY header line " + std::to_string(lines + 2) + what);
    };
    const std::string shown = "'" + Printable(line.substr(0, 40)) + "'";
    const auto not_header = [&] { return refuse(" is not a PLY header line: " + shown); };
    // A keyword begins its line and ends at a space, a tab or the line's end, as assimp matches it:
    // `end_header\x0b` was the end of the header to this check and not to assimp, which then looped
    // for ever (fuzz_mesh_ply, 2026-12-24, the seed end_header_vertical_tab.ply).
    const bool whole_word = !word.empty() && line.compare(0, word.size(), word) == 0 &&
                            (line.size() == word.size() || line[word.size()] == ' ' || line[word.size()] == '\t');
    if (!word.empty() && !whole_word)
      throw not_header();
    if (word == "end_header") {
      if (line.find_first_not_of(" \t", word.size()) != std::string::npos)
        throw not_header();
      ended = true;
      break;
    }
    // The format's header holds these keywords only. assimp reads past others, and with a garbled one
    // ("elem\x85nt vertex 8", "proper") it took a 29-digit body number for a list's size and
    // allocated 21 GB (fuzz_mesh_ply in CI's run, 2026-12-24; the seed garbled_keywords.ply).
    static const std::set<std::string> kKeywords = {"format", "element", "property", "comment", "obj_info"};
    if (!word.empty() && !kKeywords.count(word))
      throw not_header();
    // A format, element or property line is printable ASCII words, as many as its kind has: assimp read
    // `property float \x82\xf5\x8f\x8doperty float z` otherwise than this check, took the first body
    // bytes for a face's list size and allocated 12.9 GB (fuzz_mesh_ply, 2026-12-24, 108,251 executions
    // into an hour's run; the seed garbled_property_name.ply). Comments may hold anything but NUL.
    if (word == "format" || word == "element" || word == "property") {
      // assimp splits these lines at single spaces: `element \tvertex 8` was an element of 0 entries to
      // it and of 8 to this check, so the two read the body at different offsets and assimp allocated
      // 4.4 GB by a list size it took from the wrong bytes (fuzz_mesh_ply, 2026-12-24, the seed
      // element_tab.ply).
      std::string trimmed = line.substr(0, line.find_last_not_of(' ') + 1);
      if (trimmed.find('\t') != std::string::npos || trimmed.find("  ") != std::string::npos)
        throw refuse(": its words must be separated by single spaces: " + shown);
      if (std::any_of(line.begin(), line.end(), [](unsigned char c) { return c < 0x20 || c >= 0x7f; }))
        throw refuse(" holds a byte that is not printable ASCII: " + shown);
      std::istringstream all(line);
      std::vector<std::string> parts;
      for (std::string part; all >> part;) parts.push_back(part);
      const size_t expected = word != "property" ? 3 : parts.size() > 1 && parts[1] == "list" ? 5 : 3;
      if (parts.size() != expected)
        throw refuse(" has " + std::to_string(parts.size()) + " words, not " + std::to_string(expected) + ": " + shown);
    }
    if (word == "property" && elements.empty())
      throw refuse(" declares a property before any element");
    // assimp ends an element's properties at a comment and reads the properties after it as another
    // element's: `comment extra 2` among the vertex's properties moved every face 4 bytes a vertex and
    // a face's list size came from vertex bytes (8 GB; fuzz_mesh_ply, 2026-12-24, the seed
    // comment_among_properties.ply).
    if (word == "property" && after_comment)
      throw refuse(": a property after a comment line (the element's properties must come together)");
    after_comment = word == "comment" || word == "obj_info";
    if (word == "format") {
      // One format, before the elements: the byte sizes above and the walks below read the body by it.
      if (formatted || !elements.empty())
        throw refuse(": a second format line, or one after an element");
      formatted = true;
      words >> word;
      // assimp takes any other word for binary and reads the body by it.
      if (word != "ascii" && word != "binary_little_endian" && word != "binary_big_endian")
        throw InputError(file, "PLY header: unknown format '" + Printable(word.substr(0, 24)) + "'");
      binary = word != "ascii";
      big_endian = word == "binary_big_endian";
    } else if (word == "element") {
      if (!formatted) throw InputError(file, "PLY header declares an element before its format line");
      close_element();
      std::string name, count_text;
      words >> name >> count_text;
      entry_bytes = 0;
      // A count is a whole number in decimal digits, as assimp reads it.
      if (!words || count_text.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(file, "PLY header: bad element line '" + Printable(line.substr(0, 40)) + "'");
      count = std::strtod(count_text.c_str(), nullptr);
      // A name is a word: assimp read the digits that began `111...1vertex` as the count and allocated
      // 80 GB by it (fuzz_mesh_ply, 2026-12-24, the seed element_name_digits.ply).
      if (!(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_'))
        throw InputError(file, "PLY header: element name '" + Printable(name.substr(0, 24)) + "' does not begin with a letter");
      // assimp sizes an element's array by the first declaration of its name and writes every entry of
      // the later ones into it: a heap overflow inside libassimp (found by fuzz_mesh_ply under valgrind).
      if (!element_names.insert(name).second)
        throw InputError(file, "PLY header declares element '" + name + "' twice");
      elements.push_back({name, count, {}, {}});
    } else if (word == "property") {
      words >> word;
      PlyElement& element = elements.back();
      element.list_count_types.push_back("");
      std::string value_type = word;
      // A list needs at least its count, a scalar its value; ASCII at least a digit and a separator.
      if (word == "list") {
        // PCL's PLY reader aborts on a list property of the vertex element (an assertion in
        // vertexListPropertyContentCallback; found by fuzz_mesh_ply, 2026-12-24, the seed
        // vertex_list.ply); meshes and clouds carry lists on their faces only.
        if (element.name == "vertex")
          throw InputError(file, "PLY header declares a list property on element 'vertex' (lists belong to faces)");
        words >> word >> value_type;
        if (!IsCountType(word))
          throw refuse(": a list's count type must be a whole-number type, not '" + Printable(word.substr(0, 24)) + "'");
        element.list_count_types.back() = word;
      }
      // The format's types only: the binary walk below and assimp size every value by its type.
      if (BinarySize(value_type) == 0)
        throw refuse(": unknown property type '" + Printable(value_type.substr(0, 24)) + "'");
      element.value_bytes.push_back(BinarySize(value_type));
      entry_bytes += binary ? BinarySize(word) : 2;
    }
  }
  close_element();
  if (!ended) throw InputError(file, "PLY header has no end_header (truncated file?)");
  const auto header_end = in.tellg();
  in.seekg(0, std::ios::end);
  const double body = static_cast<double>(in.tellg() - header_end);
  if (least_bytes > body)
    throw InputError(file, "PLY header declares elements of at least " + ByteCount(least_bytes) + " bytes, but " +
                               ByteCount(body) + " bytes follow it (truncated file?)");
  if (!binary) {
    CheckAsciiBytes(file, in, static_cast<uint64_t>(header_end));  // after the cheap size check: it reads the whole file
    in.clear();
    in.seekg(header_end);
    CheckAsciiListSizes(file, in, elements);
  } else {
    in.clear();
    in.seekg(header_end);
    CheckBinaryListSizes(file, in, elements, big_endian, body);
  }
}

}  // namespace gf

#include "io/safetensors.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "io/files.h"

namespace slv {
namespace {

using json = nlohmann::json;

// The reference reader's HeaderTooLarge limit.
constexpr uint64_t kMaxHeaderSize = 100'000'000;
constexpr const char* kMetadataKey = "__metadata__";

struct DTypeInfo {
  DType dtype;
  const char* name;
  uint64_t size;  // bytes per element
};
constexpr DTypeInfo kDTypes[] = {
    {DType::F32, "F32", 4}, {DType::F16, "F16", 2}, {DType::BF16, "BF16", 2}, {DType::U8, "U8", 1}};

// Valid in the format but not convertible here; told apart from typos in the error message.
constexpr const char* kUnsupportedDTypes[] = {
    "BOOL",        "I8",  "F8_E5M2", "F8_E4M3", "F8_E8M0", "F8_E4M3FNUZ",
    "F8_E5M2FNUZ", "I16", "U16",     "I32",     "U32",     "C64",
    "F64",         "I64", "U64",     "F4",      "F6_E2M3", "F6_E3M2"};

const DTypeInfo& info(DType dtype) {
  return *std::find_if(std::begin(kDTypes), std::end(kDTypes),
                       [&](const DTypeInfo& d) { return d.dtype == dtype; });
}

[[noreturn]] void fail(const std::string& message) {
  throw SafetensorsError(message);
}
[[noreturn]] void fail_tensor(const std::string& name, const std::string& problem) {
  fail("tensor '" + name + "': " + problem);
}

// A JSON value for an error message, cut short so a huge header cannot make a huge message.
std::string brief(const json& value) {
  std::string s = value.dump();
  return s.size() <= 60 ? s : s.substr(0, 57) + "...";
}

// Byte-wise so the result does not depend on host endianness or alignment.
template <typename T>
T load_le(const uint8_t* p) {
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | static_cast<T>(p[i]) << (8 * i));
  return v;
}
template <typename T>
void store_le(uint8_t* p, T v) {
  for (size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// std::bit_cast is C++20.
template <typename To, typename From>
To bit_cast(From from) {
  static_assert(sizeof(To) == sizeof(From));
  To to;
  std::memcpy(&to, &from, sizeof to);
  return to;
}

// v >> shift (1 <= shift <= 31), rounded to nearest with ties to even.
uint32_t shift_round_even(uint32_t v, int shift) {
  const uint32_t rest = v & ((1u << shift) - 1), half = 1u << (shift - 1);
  v >>= shift;
  return v + (rest > half || (rest == half && (v & 1)));
}

struct Entry {
  std::string name;
  DType dtype;
  Shape shape;
  uint64_t begin, end;  // relative to the data buffer, end exclusive
};

std::string range(const Entry& e) {
  return "data_offsets [" + std::to_string(e.begin) + ", " + std::to_string(e.end) + "]";
}

DType parse_dtype(const std::string& name, const std::string& dtype) {
  for (const DTypeInfo& d : kDTypes) {
    if (dtype == d.name) return d.dtype;
  }
  const bool valid = std::any_of(std::begin(kUnsupportedDTypes), std::end(kUnsupportedDTypes),
                                 [&](const char* s) { return dtype == s; });
  fail_tensor(name, (valid ? "unsupported dtype '" : "unknown dtype '") + dtype +
                        "' (only F32, F16, BF16 and U8 can be read)");
}

bool all_unsigned(const json& array) {
  return std::all_of(array.begin(), array.end(),
                     [](const json& v) { return v.is_number_unsigned(); });
}

Entry parse_entry(const std::string& name, const json& entry) {
  if (!entry.is_object())
    fail_tensor(name, std::string("entry must be an object, got ") + entry.type_name());
  for (const char* field : {"dtype", "shape", "data_offsets"}) {
    if (!entry.contains(field)) fail_tensor(name, std::string("missing field '") + field + "'");
  }
  for (const auto& [key, value] : entry.items()) {
    if (key != "dtype" && key != "shape" && key != "data_offsets") {
      fail_tensor(name, "unexpected field '" + key + "'");
    }
  }
  const json& dtype = entry.at("dtype");
  const json& shape = entry.at("shape");
  const json& offsets = entry.at("data_offsets");
  if (!dtype.is_string()) fail_tensor(name, "dtype must be a string, got " + brief(dtype));
  // JSON parses non-negative integer literals, and only those, as unsigned numbers.
  if (!shape.is_array() || !all_unsigned(shape)) {
    fail_tensor(name, "shape must be an array of non-negative integers, got " + brief(shape));
  }
  if (!offsets.is_array() || offsets.size() != 2 || !all_unsigned(offsets)) {
    fail_tensor(name, "data_offsets must be two non-negative integers, got " + brief(offsets));
  }

  const auto begin = offsets[0].get<uint64_t>(), end = offsets[1].get<uint64_t>();
  Entry e{name, parse_dtype(name, dtype.get<std::string>()), {}, begin, end};
  if (e.begin > e.end) fail_tensor(name, range(e) + " end before they begin");
  // Dims, their running product and the byte count must all fit in Index; multiplying in file
  // order matches the reference reader's checked fold.
  const auto overflow = [&] {
    fail_tensor(name, "shape " + brief(shape) + " overflows a 64-bit size");
  };
  Index count = 1, bytes = 0;
  for (const json& d : shape) {
    const uint64_t dim = d.get<uint64_t>();
    if (dim > uint64_t(std::numeric_limits<Index>::max())) overflow();
    if (__builtin_mul_overflow(count, Index(dim), &count)) overflow();
    e.shape.push_back(Index(dim));
  }
  if (__builtin_mul_overflow(count, Index(info(e.dtype).size), &bytes)) overflow();
  if (e.end - e.begin != uint64_t(bytes)) {
    fail_tensor(name, range(e) + " hold " + std::to_string(e.end - e.begin) + " bytes, shape " +
                          to_string(e.shape) + " of " + info(e.dtype).name + " needs " +
                          std::to_string(bytes));
  }
  return e;
}

std::map<std::string, std::string> parse_metadata(const json& metadata) {
  if (!metadata.is_object()) {
    fail(std::string("__metadata__ must be an object of strings, got ") + metadata.type_name());
  }
  std::map<std::string, std::string> out;
  for (const auto& [key, value] : metadata.items()) {
    if (!value.is_string()) {
      fail("__metadata__ value for '" + key + "' must be a string, got " + value.type_name());
    }
    out[key] = value.get<std::string>();
  }
  return out;
}

json parse_header(const uint8_t* text, size_t size) {
  // nlohmann keeps the last of duplicate keys silently, but the format forbids them: track the
  // keys of every open object, at any depth.
  std::vector<std::set<std::string>> open_objects;
  const auto reject_duplicates = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      open_objects.pop_back();
    } else if (event == json::parse_event_t::key &&
               !open_objects.back().insert(parsed.get<std::string>()).second) {
      fail("duplicate key '" + parsed.get<std::string>() + "' in header");
    }
    return true;
  };
  try {
    // The lexer rejects ill-formed UTF-8 and skips trailing whitespace (the writers' padding).
    return json::parse(text, text + size, reject_duplicates);
  } catch (const json::exception& e) {
    fail(std::string("header is not valid JSON: ") + e.what());
  }
}

float decode_element(DType dtype, const uint8_t* p) {
  if (dtype == DType::F32) return bit_cast<float>(load_le<uint32_t>(p));
  if (dtype == DType::U8) return float(p[0]);
  const uint16_t bits = load_le<uint16_t>(p);
  // BF16 is the top half of a float32.
  return dtype == DType::F16 ? half_to_float(bits) : bit_cast<float>(uint32_t{bits} << 16);
}

}  // namespace

float half_to_float(uint16_t bits) {
  const uint32_t sign = uint32_t{bits & 0x8000u} << 16, exp = (bits >> 10) & 0x1f,
                 mant = bits & 0x3ff;
  // Inf and NaN (payload kept).
  if (exp == 0x1f) return bit_cast<float>(sign | 0x7f800000 | mant << 13);
  // Zero and subnormals, mant * 2^-24, are exact in float.
  if (exp == 0) return std::copysign(std::ldexp(float(mant), -24), sign ? -1.0f : 1.0f);
  return bit_cast<float>(sign | (exp + 127 - 15) << 23 | mant << 13);
}

uint16_t float_to_half(float value) {
  const uint32_t x = bit_cast<uint32_t>(value), mant = x & 0x7fffff;
  const uint32_t sign = (x >> 16) & 0x8000;
  const int exp = (x >> 23) & 0xff;
  // Inf stays inf; NaN stays a quiet NaN with the top of its payload.
  if (exp == 0xff) return uint16_t(sign | 0x7c00 | (mant ? 0x200 | mant >> 13 : 0));
  const int e = exp - 127 + 15;  // exponent rebiased for half
  if (e >= 31) return uint16_t(sign | 0x7c00);
  if (e <= 0) {
    // Half subnormals are m * 2^-24; anything below 2^-25 rounds to zero.
    if (e < -10) return uint16_t(sign);
    return uint16_t(sign | shift_round_even(mant | 0x800000, 14 - e));
  }
  // A carry out of the mantissa bumps the exponent (up to inf), which is the correct rounding.
  return uint16_t(sign | shift_round_even(uint32_t(e) << 23 | mant, 13));
}

SafetensorsFile parse_safetensors(const uint8_t* data, size_t size) {
  if (size < 8) {
    fail("file has " + std::to_string(size) + " bytes, too short for the 8-byte header length");
  }
  const uint64_t n = load_le<uint64_t>(data);
  if (n > kMaxHeaderSize) {
    fail("header length " + std::to_string(n) + " exceeds the limit of " +
         std::to_string(kMaxHeaderSize) + " bytes");
  }
  if (n > size - 8) {
    fail("header length " + std::to_string(n) + " runs past the end of the file (" +
         std::to_string(size) + " bytes)");
  }
  const json header = parse_header(data + 8, n);
  if (!header.is_object())
    fail(std::string("header must be a JSON object, got ") + header.type_name());

  SafetensorsFile file;
  std::vector<Entry> entries;
  for (const auto& [key, value] : header.items()) {
    if (key == kMetadataKey) {
      file.metadata = parse_metadata(value);
    } else {
      entries.push_back(parse_entry(key, value));
    }
  }
  // In offset order the tensors must tile the buffer from 0, as the reference reader requires.
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    return std::tie(a.begin, a.end) < std::tie(b.begin, b.end);
  });
  uint64_t covered = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    if (e.begin == covered) {
      covered = e.end;
      continue;
    }
    if (i == 0)
      fail_tensor(e.name, range(e) + " must start at 0 for the first tensor in the buffer");
    fail_tensor(e.name, range(e) + (e.begin > covered ? " leave a gap after" : " overlap") +
                            " tensor '" + entries[i - 1].name + "', which ends at " +
                            std::to_string(covered));
  }
  const uint64_t buffer = size - 8 - n;
  if (covered != buffer) {
    fail("tensors cover " + std::to_string(covered) + " bytes but the data buffer holds " +
         std::to_string(buffer) + (covered < buffer ? " (trailing bytes)" : " (truncated file)"));
  }
  // Only now, with every range inside the buffer, is any tensor data read.
  const uint8_t* base = data + 8 + n;
  for (Entry& e : entries) {
    Eigen::ArrayXf values(numel(e.shape));
    const uint64_t width = info(e.dtype).size;
    for (Index i = 0; i < values.size(); ++i) {
      values[i] = decode_element(e.dtype, base + e.begin + uint64_t(i) * width);
    }
    file.tensors.emplace(e.name, Tensor(std::move(e.shape), std::move(values)));
  }
  return file;
}

SafetensorsFile load_safetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const std::streamsize size = in ? std::streamsize(in.tellg()) : -1;
  if (size < 0) fail("cannot open '" + path + "'");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (!in.seekg(0).read(reinterpret_cast<char*>(bytes.data()), size)) {
    fail("cannot read '" + path + "'");
  }
  try {
    return parse_safetensors(bytes.data(), bytes.size());
  } catch (const SafetensorsError& e) {
    fail(path + ": " + e.what());
  }
}

std::vector<uint8_t> serialize_safetensors(const std::map<std::string, StoredTensor>& tensors,
                                           const std::map<std::string, std::string>& metadata) {
  std::vector<std::pair<std::string, StoredTensor>> order(tensors.begin(), tensors.end());
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    return info(a.second.dtype).size > info(b.second.dtype).size;  // names stay sorted within
  });
  json header = json::object();
  if (!metadata.empty()) header[kMetadataKey] = metadata;
  uint64_t offset = 0;
  for (const auto& [name, stored] : order) {
    const Tensor& t = *stored.tensor;
    if (name == kMetadataKey) fail("'__metadata__' is reserved and cannot name a tensor");
    if (stored.dtype == DType::BF16) fail_tensor(name, "BF16 can be read but not written");
    if (std::any_of(t.shape.begin(), t.shape.end(), [](Index d) { return d < 0; }) ||
        t.data.size() != numel(t.shape)) {
      fail_tensor(name, "holds " + std::to_string(t.data.size()) +
                            " values, which does not fit shape " + to_string(t.shape));
    }
    if (stored.dtype == DType::U8 && !std::all_of(t.data.begin(), t.data.end(), [](float v) {
          return v >= 0 && v <= 255 && v == std::floor(v);
        })) {
      fail_tensor(name, "U8 holds integers 0..255 only");
    }
    const uint64_t bytes = uint64_t(t.data.size()) * info(stored.dtype).size;
    header[name] = {{"dtype", info(stored.dtype).name},
                    {"shape", t.shape},
                    {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const json::exception& e) {  // names and metadata must be valid UTF-8
    fail(std::string("cannot write header: ") + e.what());
  }
  text.append((8 - text.size() % 8) % 8, ' ');  // the reference writer's 8-byte alignment

  std::vector<uint8_t> out(8 + text.size() + offset);
  store_le<uint64_t>(out.data(), text.size());
  std::memcpy(out.data() + 8, text.data(), text.size());
  uint8_t* dst = out.data() + 8 + text.size();
  for (const auto& [name, stored] : order) {
    for (float v : stored.tensor->data) {
      switch (stored.dtype) {
        case DType::F32:
          store_le(dst, bit_cast<uint32_t>(v));
          break;
        case DType::F16:
          store_le(dst, float_to_half(v));
          break;
        default:
          *dst = static_cast<uint8_t>(v);
          break;  // U8, checked above
      }
      dst += info(stored.dtype).size;
    }
  }
  return out;
}

std::vector<uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                           const std::map<std::string, std::string>& metadata,
                                           DType dtype) {
  std::map<std::string, StoredTensor> stored;
  for (const auto& [name, t] : tensors) stored.emplace(name, StoredTensor{&t, dtype});
  return serialize_safetensors(stored, metadata);
}

namespace {
void write_file(const std::string& path, const std::vector<uint8_t>& bytes) {
  try {
    write_file_bytes(path, bytes.data(), bytes.size());
  } catch (const std::runtime_error&) {
    fail("cannot write '" + path + "'");
  }
}
}  // namespace

void save_safetensors(const std::string& path, const std::map<std::string, StoredTensor>& tensors,
                      const std::map<std::string, std::string>& metadata) {
  write_file(path, serialize_safetensors(tensors, metadata));
}

void save_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                      const std::map<std::string, std::string>& metadata, DType dtype) {
  write_file(path, serialize_safetensors(tensors, metadata, dtype));
}

}  // namespace slv

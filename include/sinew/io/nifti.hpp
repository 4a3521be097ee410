// NIfTI-1 label maps as TotalSegmentator, ITK-SNAP, FSL and nibabel write them: one file (.nii),
// or one gzip stream of it (.nii.gz, where sinew is built with zlib); labels 0 to 255 stored in any
// integer type, or as whole numbers in a float type; either byte order.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/file.hpp"
#include "sinew/io/nrrd.hpp"

namespace sinew::io {

namespace detail {

/// The header's fields that the reader uses (NIfTI-1, nifti1.h: byte offsets in comments).
struct NiftiHeader {
  bool big_endian = false;
  std::array<std::uint64_t, 3> size{0, 0, 0};  ///< dim[1..3]
  int datatype = 0;                            ///< 70
  int bytes = 0;                               ///< per voxel, from bitpix (72)
  std::array<double, 3> pixdim{0, 0, 0};       ///< pixdim[1..3] (80), in the header's unit
  int space_unit = 0;                          ///< xyzt_units & 7 (123): 0 unknown, 1 m, 2 mm, 3 micron
  std::uint64_t vox_offset = 0;                ///< 108, where the voxels start
  std::uint64_t data_bytes = 0;                ///< size[0] size[1] size[2] bytes
};

/// An unsigned value of `n` bytes at p in the given byte order.
inline std::uint64_t load_bits(const std::uint8_t* p, int n, bool big_endian) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= std::uint64_t(p[big_endian ? n - 1 - i : i]) << (8 * i);
  return v;
}
inline std::int16_t load_i16(const std::uint8_t* p, bool be) {
  return std::int16_t(std::uint16_t(load_bits(p, 2, be)));
}
inline float load_f32(const std::uint8_t* p, bool be) {
  const auto u = std::uint32_t(load_bits(p, 4, be));
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

/// The datatype codes of nifti1.h that a label map may use, with their names and sizes.
struct NiftiType {
  int code;
  const char* name;
  int bytes;
  bool is_signed, is_float;
};
inline constexpr NiftiType nifti_types[] = {{2, "uint8", 1, false, false},   {256, "int8", 1, true, false},
                                            {4, "int16", 2, true, false},    {512, "uint16", 2, false, false},
                                            {8, "int32", 4, true, false},    {768, "uint32", 4, false, false},
                                            {1024, "int64", 8, true, false}, {1280, "uint64", 8, false, false},
                                            {16, "float32", 4, true, true},  {64, "float64", 8, true, true}};

inline const NiftiType* nifti_type(int code) {
  for (const NiftiType& t : nifti_types)
    if (t.code == code) return &t;
  return nullptr;
}

/// A float as a message shows it.
inline std::string shown_value(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.9g", v);
  return s;
}

/// Checks and reads the first 348 bytes of a NIfTI-1 file (n bytes at b are given); throws
/// InvalidInput naming `who` and the field's byte offset.
inline NiftiHeader parse_nifti_header(const std::uint8_t* b, std::size_t n, const std::string& who,
                                      const LoadLimits& limits) {
  constexpr std::size_t header = 348;
  if (n < header)
    throw InvalidInput(who + "truncated: a NIfTI-1 header is 348 bytes, the file has " + std::to_string(n));
  NiftiHeader h;
  const std::uint64_t le = load_bits(b, 4, false), be = load_bits(b, 4, true);
  if (le == 540 || be == 540)
    throw InvalidInput(who + "byte 0: a NIfTI-2 header (sizeof_hdr 540); sinew reads NIfTI-1 (save it as NIfTI-1)");
  if (le != header && be != header)
    throw InvalidInput(who + "byte 0: not a NIfTI-1 file (sizeof_hdr is " + std::to_string(le) + ", not 348)");
  h.big_endian = le != header;
  const bool e = h.big_endian;
  if (std::memcmp(b + 344, "ni1\0", 4) == 0)
    throw InvalidInput(who + "byte 344: magic 'ni1', the header of a .hdr/.img pair; save the volume as one .nii file");
  if (std::memcmp(b + 344, "n+1\0", 4) != 0)
    throw InvalidInput(who + "byte 344: the magic is not 'n+1' (a NIfTI-1 file)");
  // dim: a 3D volume, or one whose further dimensions are 1
  const int rank = load_i16(b + 40, e);
  if (rank < 3 || rank > 7)
    throw InvalidInput(who + "byte 40: dim[0] is " + std::to_string(rank) + "; a label map has 3 dimensions");
  for (int d = 4; d <= rank; ++d)
    if (load_i16(b + 40 + 2 * d, e) != 1)
      throw InvalidInput(who + "byte " + std::to_string(40 + 2 * d) + ": dim[" + std::to_string(d) + "] is " +
                         std::to_string(load_i16(b + 40 + 2 * d, e)) + "; one 3D label map is read, not a series");
  std::uint64_t voxels = 1;
  for (int d = 0; d < 3; ++d) {
    const int s = load_i16(b + 42 + 2 * d, e);
    if (s < 1)
      throw InvalidInput(who + "byte " + std::to_string(42 + 2 * d) + ": dim[" + std::to_string(d + 1) + "] is " +
                         std::to_string(s) + "; sizes must be positive");
    h.size[std::size_t(d)] = std::uint64_t(s);
    voxels *= std::uint64_t(s);  // at most 32767^3 < 2^45: no overflow
  }
  if (voxels > limits.max_voxels)
    throw InvalidInput(who + "byte 42: " + std::to_string(h.size[0]) + " x " + std::to_string(h.size[1]) + " x " +
                       std::to_string(h.size[2]) + " voxels, more than the " + std::to_string(limits.max_voxels) +
                       " a volume may have here (LoadLimits::max_voxels)");
  h.datatype = load_i16(b + 70, e);
  const NiftiType* t = nifti_type(h.datatype);
  if (t == nullptr)
    throw InvalidInput(who + "byte 70: datatype " + std::to_string(h.datatype) +
                       " is not a label type (an integer type, or float32 or float64 holding whole numbers)");
  const int bitpix = load_i16(b + 72, e);
  if (bitpix != 8 * t->bytes)
    throw InvalidInput(who + "byte 72: bitpix " + std::to_string(bitpix) + " does not match datatype " + t->name +
                       " (" + std::to_string(8 * t->bytes) + " bits)");
  h.bytes = t->bytes;
  h.data_bytes = voxels * std::uint64_t(t->bytes);
  // scl_slope 0 or NaN: no scaling (nifti1.h; nibabel writes NaN); slope 1 with offset 0 or NaN: none either
  const double slope = load_f32(b + 112, e), inter = load_f32(b + 116, e);
  const bool unscaled = slope == 0 || std::isnan(slope) || (slope == 1 && (inter == 0 || std::isnan(inter)));
  if (!unscaled)
    throw InvalidInput(who + "byte 112: the header scales the values (scl_slope " + shown_value(slope) +
                       ", scl_inter " + shown_value(inter) + "); labels must be stored as they are");
  const double offset = load_f32(b + 108, e);
  if (!(offset >= 352 && offset <= double(limits.max_file_bytes) && offset == std::floor(offset)))
    throw InvalidInput(who + "byte 108: vox_offset " + shown_value(offset) +
                       " is not a whole number of bytes from 352 (the header and its extension flag) up");
  h.vox_offset = std::uint64_t(offset);
  h.space_unit = b[123] & 7;
  if (h.space_unit > 3)
    throw InvalidInput(who + "byte 123: xyzt_units' spatial code " + std::to_string(h.space_unit) +
                       " is not a unit of length (0 unknown, 1 m, 2 mm, 3 micron)");
  for (int d = 0; d < 3; ++d) {
    h.pixdim[std::size_t(d)] = load_f32(b + 80 + 4 * d, e);
    if (h.space_unit != 0 && !(h.pixdim[std::size_t(d)] > 0 && std::isfinite(h.pixdim[std::size_t(d)])))
      throw InvalidInput(who + "byte " + std::to_string(80 + 4 * d) + ": pixdim[" + std::to_string(d + 1) + "] is " +
                         shown_value(h.pixdim[std::size_t(d)]) + "; a voxel's size must be positive");
  }
  return h;
}

/// The labels of the voxels at b (h.data_bytes of them, in the header's type and byte order);
/// throws InvalidInput naming the first voxel that is not a whole number from 0 to 255.
inline std::vector<std::uint8_t> nifti_labels(const NiftiHeader& h, const std::uint8_t* b, const std::string& who) {
  const NiftiType& t = *nifti_type(h.datatype);
  const std::size_t n = std::size_t(h.size[0] * h.size[1] * h.size[2]);
  std::vector<std::uint8_t> out(n);
  if (t.code == 2) {
    std::memcpy(out.data(), b, n);
    return out;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint64_t bits = load_bits(b + i * std::size_t(t.bytes), t.bytes, h.big_endian);
    double v;
    if (t.is_float && t.bytes == 4) {
      float f;
      const auto u = std::uint32_t(bits);
      std::memcpy(&f, &u, 4);
      v = f;
    } else if (t.is_float) {
      std::memcpy(&v, &bits, 8);
    } else if (t.is_signed) {
      const int shift = 64 - 8 * t.bytes;  // sign-extend
      v = double(std::int64_t(bits << shift) >> shift);
    } else {
      v = bits > 255 ? 256.0 : double(bits);
    }
    if (!(v >= 0 && v <= 255 && v == std::floor(v))) {
      const std::size_t x = i % std::size_t(h.size[0]), y = i / std::size_t(h.size[0]) % std::size_t(h.size[1]),
                        z = i / std::size_t(h.size[0] * h.size[1]);
      const std::string value = !t.is_float && !t.is_signed && bits > 255 ? std::to_string(bits) : shown_value(v);
      throw InvalidInput(who + "voxel (" + std::to_string(x) + ", " + std::to_string(y) + ", " + std::to_string(z) +
                         ") at byte " + std::to_string(h.vox_offset + i * std::size_t(t.bytes)) + " is " + value +
                         " (" + t.name + "); labels are whole numbers from 0 to 255");
    }
    out[i] = std::uint8_t(v);
  }
  return out;
}

#if defined(SINEW_WITH_ZLIB)
/// The first `want` bytes that a gzip stream inflates to (fewer where it ends first, or breaks).
inline std::vector<std::uint8_t> gunzip_prefix(const std::uint8_t* in, std::size_t n, std::size_t want) {
  std::vector<std::uint8_t> out(want);
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) return {};
  z.next_in = const_cast<Bytef*>(in);
  z.avail_in = static_cast<uInt>(std::min<std::size_t>(n, std::numeric_limits<uInt>::max()));
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(want);
  while (z.avail_out > 0 && inflate(&z, Z_NO_FLUSH) == Z_OK) {
  }
  out.resize(want - z.avail_out);
  inflateEnd(&z);
  return out;
}
#endif

}  // namespace detail

/// Parses the bytes `b` of a NIfTI-1 label map (a single-file .nii, or a gzip stream of one),
/// `name` naming it in errors. Voxel (i, j, k) goes to data[(k ny + j) nx + i], as a NRRD volume's
/// (i fastest in the file, k the slice); `spacing` is pixdim[1..3] in metres by xyzt_units (m, mm
/// or micron), or zeros where xyzt_units gives no unit. Throws InvalidInput naming the file and
/// the byte offset for: a header that is short, of NIfTI-2, of a .hdr/.img pair, or not NIfTI;
/// other than 3 dimensions; more voxels than limits.max_voxels (before anything of that size is
/// allocated); a datatype that cannot hold labels, or a bitpix that does not match it; scaled
/// values (scl_slope); a vox_offset that is not whole or below 352; a voxel size that is not
/// positive where a unit is given; voxel data that are short, or followed by more bytes; a voxel
/// that is not a whole number from 0 to 255; and corrupt or truncated gzip data.
/// Format: nifti.nimh.nih.gov/nifti-1 (nifti1.h).
inline Volume parse_nifti(const std::vector<std::uint8_t>& b, const std::string& name, const LoadLimits& limits = {}) {
  const std::string who = name + ": ";
  const bool gzip = b.size() >= 2 && b[0] == 0x1f && b[1] == 0x8b;
  std::vector<std::uint8_t> inflated;
  const std::vector<std::uint8_t>* file = &b;
  detail::NiftiHeader h;
  if (gzip) {
#if defined(SINEW_WITH_ZLIB)
    const std::string in_gzip = who + "(inflated) ";
    const std::vector<std::uint8_t> head = detail::gunzip_prefix(b.data(), b.size(), 348);
    h = detail::parse_nifti_header(head.data(), head.size(), in_gzip, limits);
    if (h.data_bytes > limits.max_file_bytes || h.vox_offset > limits.max_file_bytes - h.data_bytes)
      throw InvalidInput(in_gzip + "vox_offset " + std::to_string(h.vox_offset) + " and " +
                         std::to_string(h.data_bytes) + " bytes of voxels are more than the " +
                         std::to_string(limits.max_file_bytes) +
                         " bytes a file may have here (LoadLimits::max_file_bytes)");
    const std::uint64_t total = h.vox_offset + h.data_bytes;
    if (total > detail::max_inflated(b.size()))
      throw InvalidInput(in_gzip + "the header declares " + std::to_string(total) + " bytes, more than the " +
                         std::to_string(b.size()) + " bytes of gzip data can inflate to");
    inflated = detail::gunzip(who, b.data(), b.size(), std::size_t(total));
    file = &inflated;
#else
    throw InvalidInput(who + "a gzip-compressed NIfTI (.nii.gz) needs sinew built with zlib (SINEW_WITH_ZLIB)");
#endif
  } else {
    h = detail::parse_nifti_header(b.data(), b.size(), who, limits);
  }
  const std::string where = gzip ? who + "(inflated) " : who;
  const std::uint64_t size = file->size();
  if (h.vox_offset > size || size - h.vox_offset < h.data_bytes)
    throw InvalidInput(where + "truncated: " + std::to_string(h.size[0]) + " x " + std::to_string(h.size[1]) + " x " +
                       std::to_string(h.size[2]) + " voxels need " + std::to_string(h.data_bytes) +
                       " bytes from vox_offset " + std::to_string(h.vox_offset) + ", the file has " +
                       std::to_string(size > h.vox_offset ? size - h.vox_offset : 0));
  if (size - h.vox_offset > h.data_bytes)
    throw InvalidInput(where + std::to_string(size - h.vox_offset - h.data_bytes) + " bytes follow the " +
                       std::to_string(h.data_bytes) + " bytes of voxels (dimensions that do not match the data)");
  Volume vol;
  vol.size = {int(h.size[0]), int(h.size[1]), int(h.size[2])};
  vol.data_offset = std::size_t(h.vox_offset);
  vol.data = detail::nifti_labels(h, file->data() + h.vox_offset, where);
  const double unit[4] = {0, 1, 1e-3, 1e-6};
  for (int d = 0; d < 3; ++d) vol.spacing[std::size_t(d)] = h.pixdim[std::size_t(d)] * unit[h.space_unit];
  return vol;
}

/// Reads the NIfTI-1 label map at `path` (parse_nifti); the file must be a regular file of at
/// most `limits.max_file_bytes`.
inline Volume read_nifti(const std::filesystem::path& path, const LoadLimits& limits = {}) {
  return parse_nifti(read_bytes(path, limits.max_file_bytes), sinew::io::detail::printable(path), limits);
}

/// Whether `path` names a NIfTI file by its extension (.nii or .nii.gz, any case).
inline bool is_nifti_path(const std::filesystem::path& path) {
  std::string s = path.filename().string();
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  auto ends = [&](const std::string& tail) {
    return s.size() > tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
  };
  return ends(".nii") || ends(".nii.gz");
}

/// Writes `vol` as a single-file NIfTI-1 (.nii, little-endian uint8, no compression) with voxel
/// size `spacing` [m], stored as pixdim in mm (xyzt_units mm), by way of a temporary name.
inline void write_nifti(const std::filesystem::path& path, const Volume& vol, const std::array<double, 3>& spacing) {
  const bool fits = vol.size[0] >= 1 && vol.size[1] >= 1 && vol.size[2] >= 1 && vol.size[0] <= 32767 &&
                    vol.size[1] <= 32767 && vol.size[2] <= 32767;
  sinew::detail::require(
      fits && vol.data.size() == std::size_t(vol.size[0]) * std::size_t(vol.size[1]) * std::size_t(vol.size[2]),
      "write_nifti: sizes must be 1 to 32767 (NIfTI-1's dim) and match the data");
  std::vector<std::uint8_t> b(352, 0);
  auto put = [&](std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b[at + std::size_t(i)] = std::uint8_t(v >> (8 * i));
  };
  auto put_f32 = [&](std::size_t at, float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    put(at, u, 4);
  };
  put(0, 348, 4);
  put(40, 3, 2);
  for (int d = 0; d < 3; ++d) put(42 + 2 * std::size_t(d), std::uint64_t(vol.size[std::size_t(d)]), 2);
  for (int d = 3; d < 7; ++d) put(42 + 2 * std::size_t(d), 1, 2);
  put(70, 2, 2);  // uint8
  put(72, 8, 2);
  put_f32(76, 1);  // qfac
  for (int d = 0; d < 3; ++d) put_f32(80 + 4 * std::size_t(d), float(spacing[std::size_t(d)] * 1e3));
  put_f32(108, 352);
  put_f32(112, 1);
  b[123] = 2;  // mm
  std::memcpy(b.data() + 344, "n+1\0", 4);
  b.insert(b.end(), vol.data.begin(), vol.data.end());
  write_bytes(path, b);
}

}  // namespace sinew::io

// A labelled slice stack: a manifest (format version 1) naming the voxel spacing, the labels'
// tissues and the slice images (binary PGM) or one NRRD or NIfTI-1 volume; loaded and checked.
#pragma once

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <new>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/nifti.hpp"
#include "sinew/io/nrrd.hpp"
#include "sinew/io/pgm.hpp"
#include "sinew/io/png.hpp"

namespace sinew::io {

/// What a label stands for.
enum class TissueKind { background, bone, muscle, fat, skin };

struct LabelInfo {
  TissueKind kind = TissueKind::background;
  std::string name;      ///< bone or muscle name (e.g. femur, biceps_femoris_long); kind name otherwise
  std::size_t line = 0;  ///< manifest line that declared it
};

/// The manifest (docs/slices.md). One statement a line, `#` starts a comment:
///
///     sinew-slices 1
///     spacing 0.001 0.001 0.005          # x, y within a slice and z between slices [m]
///     origin -0.12 0.12 -0.06            # optional: where the top slice's corner lies [m]
///     label 0 background
///     label 1 bone femur
///     label 4 muscle biceps_femoris_long
///     label 10 fat
///     label 11 skin
///     slice slice_000.pgm                # top to bottom, one line each (.pgm, or .png) ...
///     volume leg.nrrd                    # ... or one volume instead (.nrrd, .nii or .nii.gz)
struct Manifest {
  std::filesystem::path path;  ///< the manifest file; image paths are relative to its folder
  int version = 0;
  std::array<double, 3> spacing{0, 0, 0};
  /// World position [m] of the top-left corner of the first (top) slice; image x runs along
  /// world +x, image rows (y down) along world -y, and slices downwards along world -z.
  std::array<double, 3> origin{0, 0, 0};
  std::map<int, LabelInfo> labels;
  std::vector<std::filesystem::path> slices;
  std::filesystem::path volume;
};

/// The loaded stack: labels of voxel (x, y, z) at labels[(z * ny + y) * nx + x], z the slice.
struct SliceStack {
  Manifest manifest;
  std::array<int, 3> size{0, 0, 0};
  std::vector<std::uint8_t> labels;
  std::uint8_t at(int x, int y, int z) const {
    return labels[(std::size_t(z) * std::size_t(size[1]) + std::size_t(y)) * std::size_t(size[0]) + std::size_t(x)];
  }
};

/// The manifest's names of the tissue kinds, in the order of TissueKind.
inline constexpr const char* kind_names[] = {"background", "bone", "muscle", "fat", "skin"};

inline const char* kind_name(TissueKind k) { return kind_names[static_cast<int>(k)]; }

namespace detail {

/// `word` as a finite number, all of it (no trailing characters, no hex, inf or nan).
inline bool parse_number(const std::string& word, double& out) {
  if (word.empty() || word.size() > 64) return false;
  const char* first = word.data();
  if (*first == '+') ++first;  // from_chars takes no plus sign
  double v = 0;
  const auto [end, ec] = std::from_chars(first, word.data() + word.size(), v, std::chars_format::general);
  if (ec != std::errc() || end != word.data() + word.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

/// A bone's or muscle's name: letters, digits, '_', '-' and '.', at most 64 of them (names appear
/// in messages, in the .glb's JSON and in file names).
inline bool valid_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') return false;
  return true;
}

}  // namespace detail

/// Parses a manifest's `text`, read from `path` (image paths are relative to its folder). The
/// grammar is strict (docs/slices.md): `sinew-slices 1` first and once; `spacing` once, each value
/// within [limits.min_spacing, limits.max_spacing]; `origin` at most once, within
/// limits.max_origin; one `volume` or `slice` lines, not both; no words beyond a statement's;
/// numbers written whole. Throws InvalidInput naming the file and line of the first problem.
inline Manifest parse_manifest(const std::string& text, const std::filesystem::path& path,
                               const LoadLimits& limits = {}) {
  Manifest m;
  m.path = path;
  const std::string file = detail::printable(path);
  std::size_t line_no = 0, spacing_line = 0, origin_line = 0, volume_line = 0, first_slice_line = 0;
  const std::filesystem::path dir = path.parent_path();
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t eol = std::min(text.find('\n', at), text.size());
    const std::string raw = text.substr(at, eol - at);
    at = eol + 1;
    ++line_no;
    const std::string where = file + ": line " + std::to_string(line_no) + ": ";
    if (raw.find('\0') != std::string::npos) throw InvalidInput(where + "a NUL byte (a manifest is text)");
    const std::vector<std::string> w = detail::words(raw.substr(0, raw.find('#')));
    if (w.empty()) continue;
    const std::string& key = w[0];
    // a statement of min_words to max_words after its key, or an error naming what it needs
    auto expect = [&](std::size_t min_words, std::size_t max_words, const std::string& needs) {
      if (w.size() - 1 < min_words) throw InvalidInput(where + key + " needs " + needs);
      if (w.size() - 1 > max_words)
        throw InvalidInput(where + "unexpected '" + w[max_words + 1] + "' after the " + key + " statement (" + key +
                           " takes " + needs + ")");
    };
    auto three_numbers = [&](const std::string& needs) {
      expect(3, 3, needs);
      std::array<double, 3> v{};
      for (std::size_t i = 0; i < 3; ++i)
        if (!detail::parse_number(w[i + 1], v[i]))
          throw InvalidInput(where + key + " needs " + needs + ", not '" + w[i + 1] + "'");
      return v;
    };
    auto out_of_range = [&](const char* what, double x, const std::string& range) {
      std::ostringstream text_of;
      text_of << what << ' ' << x << " m is " << range << " (LoadLimits)";
      return InvalidInput(where + text_of.str());
    };
    if (m.version == 0 && key != "sinew-slices")
      throw InvalidInput(where + "the first statement must be 'sinew-slices 1' (the format and its version)");
    if (key == "sinew-slices") {
      if (m.version != 0) throw InvalidInput(where + "a second 'sinew-slices' line (the version is given once, first)");
      expect(1, 1, "its format version");
      if (w[1] != "1") throw InvalidInput(where + "format version " + w[1] + " is not 1, the one this sinew reads");
      m.version = 1;
    } else if (key == "spacing") {
      if (spacing_line)
        throw InvalidInput(where + "a second spacing (the first is on line " + std::to_string(spacing_line) + ")");
      const std::string needs = "three positive numbers in metres (x, y, z)";
      const std::array<double, 3> v = three_numbers(needs);
      for (const double x : v)
        if (!(x > 0)) throw InvalidInput(where + "spacing needs " + needs);
      std::ostringstream range;
      range << "outside " << limits.min_spacing << " to " << limits.max_spacing
            << " m, the voxel sizes of a body; the spacing is in metres";
      for (const double x : v)
        if (x < limits.min_spacing || x > limits.max_spacing) throw out_of_range("spacing", x, range.str());
      m.spacing = v;
      spacing_line = line_no;
    } else if (key == "origin") {
      if (origin_line)
        throw InvalidInput(where + "a second origin (the first is on line " + std::to_string(origin_line) + ")");
      const std::array<double, 3> v = three_numbers("three finite numbers in metres (x, y, z)");
      std::ostringstream range;
      range << "farther than " << limits.max_origin << " m from the model's frame";
      for (const double x : v)
        if (std::abs(x) > limits.max_origin) throw out_of_range("origin", x, range.str());
      m.origin = v;
      origin_line = line_no;
    } else if (key == "label") {
      expect(2, 3, "a number 0..255, a tissue kind and, for a bone or muscle, a name");
      std::uint64_t value = 0;
      if (!detail::parse_count(w[1], 255, value))
        throw InvalidInput(where + "a label is a number 0..255, not '" + w[1] + "'");
      const std::string& kind = w[2];
      LabelInfo info;
      info.line = line_no;
      const auto* named = std::find(std::begin(kind_names), std::end(kind_names), kind);
      if (named == std::end(kind_names))
        throw InvalidInput(where + "tissue kind '" + kind + "' is not background, bone, muscle, fat or skin");
      info.kind = static_cast<TissueKind>(named - std::begin(kind_names));
      const std::string name = w.size() > 3 ? w[3] : std::string();
      if ((info.kind == TissueKind::bone || info.kind == TissueKind::muscle) && name.empty())
        throw InvalidInput(where + "a " + kind + " label needs a name (e.g. femur, biceps_femoris_long)");
      if (!name.empty() && !detail::valid_name(name))
        throw InvalidInput(where + "the name '" + name + "' is not 1 to 64 letters, digits, '_', '-' or '.'");
      info.name = name.empty() ? kind : name;
      const int label = int(value);
      if (m.labels.count(label))
        throw InvalidInput(where + "label " + std::to_string(label) + " was declared on line " +
                           std::to_string(m.labels[label].line));
      for (const auto& [v, other] : m.labels)
        if (other.name == info.name && info.kind != TissueKind::background)
          throw InvalidInput(where + "the name '" + info.name + "' is label " + std::to_string(v) + " already");
      m.labels[label] = info;
    } else if (key == "slice") {
      expect(1, 1, "a file name (without spaces)");
      if (volume_line)
        throw InvalidInput(where + "a slice, but line " + std::to_string(volume_line) +
                           " names a volume; give either slice lines or one volume line");
      if (m.slices.size() >= limits.max_slices)
        throw InvalidInput(where + "more than the " + std::to_string(limits.max_slices) +
                           " slices a stack may have here (LoadLimits::max_slices)");
      if (m.slices.empty()) first_slice_line = line_no;
      m.slices.push_back(dir / w[1]);
    } else if (key == "volume") {
      expect(1, 1, "a file name (without spaces)");
      if (volume_line)
        throw InvalidInput(where + "a second volume (the first is on line " + std::to_string(volume_line) + ")");
      if (first_slice_line)
        throw InvalidInput(where + "a volume, but line " + std::to_string(first_slice_line) +
                           " names a slice; give either slice lines or one volume line");
      m.volume = dir / w[1];
      volume_line = line_no;
    } else {
      throw InvalidInput(where + "unknown statement '" + key +
                         "' (sinew-slices, spacing, origin, label, slice, volume)");
    }
  }
  const std::string who = file + ": ";
  if (m.version == 0) throw InvalidInput(who + "no statement (a manifest starts with 'sinew-slices 1')");
  if (spacing_line == 0) throw InvalidInput(who + "no spacing statement");
  if (m.labels.empty()) throw InvalidInput(who + "no label statements");
  if (m.slices.empty() && m.volume.empty()) throw InvalidInput(who + "give either slice lines or one volume line");
  return m;
}

/// Reads and parses the manifest at `path` (parse_manifest): a regular file of at most
/// `limits.max_manifest_bytes`.
inline Manifest read_manifest(const std::filesystem::path& path, const LoadLimits& limits = {}) {
  const std::vector<std::uint8_t> b = read_bytes(path, limits.max_manifest_bytes);
  return parse_manifest(std::string(b.begin(), b.end()), path, limits);
}

namespace detail {

/// The voxel size a volume's header gives (Volume::spacing, where it gives one) against the
/// manifest's spacing: InvalidInput naming both where an axis differs by more than 1 %.
inline void check_volume_spacing(const Manifest& m, const Volume& v) {
  if (v.spacing == std::array<double, 3>{0, 0, 0}) return;
  for (std::size_t d = 0; d < 3; ++d)
    if (!(std::abs(v.spacing[d] - m.spacing[d]) <= 0.01 * m.spacing[d])) {
      std::ostringstream e;
      e.precision(6);
      e << printable(m.volume) << ": the header's voxel size " << v.spacing[0] << " x " << v.spacing[1] << " x "
        << v.spacing[2] << " m (pixdim by xyzt_units) disagrees with the manifest's spacing " << m.spacing[0] << ' '
        << m.spacing[1] << ' ' << m.spacing[2] << " m (" << printable(m.path) << ") by "
        << 100 * std::abs(v.spacing[d] - m.spacing[d]) / m.spacing[d] << " % along "
        << "xyz"[d] << ", more than 1 %; correct one of them";
      throw InvalidInput(e.str());
    }
}

/// load_slice_stack's work, whose allocation and file-system failures it names.
inline SliceStack load_checked(const std::filesystem::path& manifest_path, const LoadLimits& limits) {
  SliceStack st;
  st.manifest = read_manifest(manifest_path, limits);
  const Manifest& m = st.manifest;
  std::vector<std::size_t> offsets;  // where each slice's pixels start in its file
  if (!m.volume.empty()) {
    Volume v = is_nifti_path(m.volume) ? read_nifti(m.volume, limits) : read_nrrd(m.volume, limits);
    check_volume_spacing(m, v);
    if (std::uint64_t(v.size[2]) > limits.max_slices)
      throw InvalidInput(printable(m.volume) + ": " + std::to_string(v.size[2]) + " slices, more than the " +
                         std::to_string(limits.max_slices) + " a stack may have here (LoadLimits::max_slices)");
    st.size = v.size;
    st.labels = std::move(v.data);
  } else {
    for (std::size_t k = 0; k < m.slices.size(); ++k) {
      const std::string ext = m.slices[k].extension().string();
      ImageFile f = ext == ".png" || ext == ".PNG" ? read_png(m.slices[k], limits) : read_pgm(m.slices[k], limits);
      if (k == 0) {
        // the whole stack's size from the first slice, before the others are read
        const std::uint64_t voxels = std::uint64_t(f.image.width) * std::uint64_t(f.image.height) * m.slices.size();
        if (voxels > limits.max_voxels)
          throw InvalidInput(printable(m.path) + ": " + std::to_string(m.slices.size()) + " slices of " +
                             std::to_string(f.image.width) + " x " + std::to_string(f.image.height) + " pixels are " +
                             std::to_string(voxels) + " voxels, more than the " + std::to_string(limits.max_voxels) +
                             " a stack may have here (LoadLimits::max_voxels)");
        st.size = {f.image.width, f.image.height, int(m.slices.size())};
        st.labels.reserve(std::size_t(voxels));
      } else if (f.image.width != st.size[0] || f.image.height != st.size[1]) {
        throw InvalidInput(m.slices[k].string() + ": " + std::to_string(f.image.width) + " x " +
                           std::to_string(f.image.height) + " pixels, but " + m.slices[0].string() + " has " +
                           std::to_string(st.size[0]) + " x " + std::to_string(st.size[1]));
      }
      offsets.push_back(f.data_offset);
      st.labels.insert(st.labels.end(), f.image.pixels.begin(), f.image.pixels.end());
    }
  }
  // every voxel's label is declared; every declared tissue occurs
  std::array<bool, 256> seen{};
  const std::size_t per_slice = std::size_t(st.size[0]) * std::size_t(st.size[1]);
  for (std::size_t i = 0; i < st.labels.size(); ++i) {
    const int label = st.labels[i];
    if (!seen[std::size_t(label)] && !m.labels.count(label)) {
      const std::size_t z = i / per_slice, r = i % per_slice;
      const std::string place = "pixel (" + std::to_string(r % std::size_t(st.size[0])) + ", " +
                                std::to_string(r / std::size_t(st.size[0])) + ")";
      const std::string file = m.volume.empty() ? m.slices[z].string() : m.volume.string();
      const bool png = m.volume.empty() && offsets[z] == 0;  // compressed: no byte offset of a pixel
      const std::size_t offset = m.volume.empty() ? offsets[z] + r : i;
      throw InvalidInput(file + ": " + place + (m.volume.empty() ? "" : " of slice " + std::to_string(z)) +
                         (png ? std::string() : " at byte offset " + std::to_string(offset)) +
                         (m.volume.empty() ? "" : " of the data") + " has label " + std::to_string(label) + ", which " +
                         m.path.string() + " does not declare");
    }
    seen[std::size_t(label)] = true;
  }
  for (const auto& [label, info] : m.labels)
    if (info.kind != TissueKind::background && !seen[std::size_t(label)])
      throw InvalidInput(m.path.string() + ": line " + std::to_string(info.line) + ": label " + std::to_string(label) +
                         " (" + kind_name(info.kind) + " " + info.name + ") appears in no slice");
  return st;
}

}  // namespace detail

/// Loads the stack a manifest names and checks it: every image a regular file, readable and whole,
/// every slice of one size, at most `limits.max_voxels` voxels in all (checked from the first
/// slice, before the others are read), every label known to the manifest, and every declared
/// tissue (other than background) present in some slice. Throws InvalidInput naming the file, and
/// the line, pixel or byte offset; an allocation that fails (the machine's memory: the limits bound
/// what a file can ask for) is an InvalidInput naming the manifest too.
inline SliceStack load_slice_stack(const std::filesystem::path& manifest_path, const LoadLimits& limits = {}) {
  try {
    return detail::load_checked(manifest_path, limits);
  } catch (const std::bad_alloc&) {
    throw InvalidInput(detail::printable(manifest_path) + ": not enough memory to load the stack");
  } catch (const std::filesystem::filesystem_error& e) {
    throw InvalidInput(detail::printable(manifest_path) + ": " + e.what());
  }
}

/// Writes `stack` to `folder` as the loader reads it: one binary PGM a slice (slice_000.pgm, ...)
/// and manifest.txt naming them (its slice and volume fields are ignored). Returns the manifest's
/// path. Every file goes to a temporary name first and is renamed when whole.
inline std::filesystem::path write_slice_stack(const SliceStack& stack, const std::filesystem::path& folder) {
  sinew::detail::require(
      stack.size[0] > 0 && stack.size[1] > 0 && stack.size[2] > 0 &&
          stack.labels.size() == std::size_t(stack.size[0]) * std::size_t(stack.size[1]) * std::size_t(stack.size[2]),
      "write_slice_stack: the labels do not match the stack's size");
  std::filesystem::create_directories(folder);
  const Manifest& m = stack.manifest;
  std::ostringstream out;
  out.precision(17);
  out << "sinew-slices 1\n"
      << "spacing " << m.spacing[0] << ' ' << m.spacing[1] << ' ' << m.spacing[2] << "    # metres: x, y, z\n"
      << "origin " << m.origin[0] << ' ' << m.origin[1] << ' ' << m.origin[2] << "    # top slice's corner\n";
  for (const auto& [label, info] : m.labels) {
    out << "label " << label << ' ' << kind_name(info.kind);
    if (info.kind == TissueKind::bone || info.kind == TissueKind::muscle) out << ' ' << info.name;
    out << '\n';
  }
  const std::size_t per_slice = std::size_t(stack.size[0]) * std::size_t(stack.size[1]);
  for (int z = 0; z < stack.size[2]; ++z) {
    char name[32];
    std::snprintf(name, sizeof name, "slice_%03d.pgm", z);
    Image img{stack.size[0], stack.size[1], {}};
    img.pixels.assign(stack.labels.begin() + std::ptrdiff_t(std::size_t(z) * per_slice),
                      stack.labels.begin() + std::ptrdiff_t(std::size_t(z + 1) * per_slice));
    write_pgm(folder / name, img);
    out << "slice " << name << '\n';
  }
  const std::string text = out.str();
  const std::filesystem::path path = folder / "manifest.txt";
  write_bytes(path, std::vector<std::uint8_t>(text.begin(), text.end()));
  return path;
}

}  // namespace sinew::io

// A labelled slice stack: a manifest (format version 1) naming the voxel spacing, the labels'
// tissues and the slice images (binary PGM) or one NRRD volume; loaded and checked.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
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
///     volume leg.nrrd                    # ... or one NRRD volume instead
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

/// Parses a manifest; throws InvalidInput naming the file and line of the first problem.
inline Manifest read_manifest(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw InvalidInput(path.string() + ": cannot open for reading");
  Manifest m;
  m.path = path;
  std::string raw;
  std::size_t line_no = 0, spacing_line = 0;
  const std::filesystem::path dir = path.parent_path();
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string where = path.string() + ": line " + std::to_string(line_no) + ": ";
    std::istringstream s(raw.substr(0, raw.find('#')));
    std::string key;
    if (!(s >> key)) continue;
    std::string extra;
    if (m.version == 0 && key != "sinew-slices")
      throw InvalidInput(where + "the first statement must be 'sinew-slices 1' (the format and its version)");
    if (key == "sinew-slices") {
      if (!(s >> m.version) || m.version != 1)
        throw InvalidInput(where + "format version " + std::to_string(m.version) +
                           " is not 1, the one this sinew reads");
    } else if (key == "spacing") {
      double x = 0, y = 0, z = 0;
      if (!(s >> x >> y >> z) || !(x > 0) || !(y > 0) || !(z > 0) || (s >> extra))
        throw InvalidInput(where + "spacing needs three positive numbers in metres (x, y, z)");
      m.spacing = {x, y, z};
      spacing_line = line_no;
    } else if (key == "origin") {
      double x = 0, y = 0, z = 0;
      if (!(s >> x >> y >> z) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || (s >> extra))
        throw InvalidInput(where + "origin needs three finite numbers in metres (x, y, z)");
      m.origin = {x, y, z};
    } else if (key == "label") {
      int value = -1;
      std::string kind, name;
      if (!(s >> value) || value < 0 || value > 255) throw InvalidInput(where + "a label is a number 0..255");
      if (!(s >> kind)) throw InvalidInput(where + "label " + std::to_string(value) + " needs a tissue kind");
      LabelInfo info;
      info.line = line_no;
      const auto* named = std::find(std::begin(kind_names), std::end(kind_names), kind);
      if (named == std::end(kind_names))
        throw InvalidInput(where + "tissue kind '" + kind + "' is not background, bone, muscle, fat or skin");
      info.kind = static_cast<TissueKind>(named - std::begin(kind_names));
      s >> name;
      if ((info.kind == TissueKind::bone || info.kind == TissueKind::muscle) && name.empty())
        throw InvalidInput(where + "a " + kind + " label needs a name (e.g. femur, biceps_femoris_long)");
      info.name = name.empty() ? kind : name;
      if (s >> extra) throw InvalidInput(where + "unexpected '" + extra + "' after the label's name");
      if (m.labels.count(value))
        throw InvalidInput(where + "label " + std::to_string(value) + " was declared on line " +
                           std::to_string(m.labels[value].line));
      for (const auto& [v, other] : m.labels)
        if (other.name == info.name && info.kind != TissueKind::background)
          throw InvalidInput(where + "the name '" + info.name + "' is label " + std::to_string(v) + " already");
      m.labels[value] = info;
    } else if (key == "slice") {
      std::string file;
      if (!(s >> file)) throw InvalidInput(where + "slice needs a file name");
      m.slices.push_back(dir / file);
    } else if (key == "volume") {
      std::string file;
      if (!(s >> file)) throw InvalidInput(where + "volume needs a file name");
      m.volume = dir / file;
    } else {
      throw InvalidInput(where + "unknown statement '" + key +
                         "' (sinew-slices, spacing, origin, label, slice, volume)");
    }
  }
  const std::string who = path.string() + ": ";
  if (m.version == 0) throw InvalidInput(who + "empty manifest (no 'sinew-slices 1')");
  if (spacing_line == 0) throw InvalidInput(who + "no spacing statement");
  if (m.labels.empty()) throw InvalidInput(who + "no label statements");
  if (m.slices.empty() == m.volume.empty()) throw InvalidInput(who + "give either slice lines or one volume line");
  return m;
}

/// Loads the stack a manifest names and checks it: every image readable and whole, every slice
/// of one size, every label known to the manifest, and every declared tissue (other than
/// background) present in some slice. Throws InvalidInput naming the file, and the line, pixel
/// or byte offset.
inline SliceStack load_slice_stack(const std::filesystem::path& manifest_path) {
  SliceStack st;
  st.manifest = read_manifest(manifest_path);
  const Manifest& m = st.manifest;
  std::vector<std::size_t> offsets;  // where each slice's pixels start in its file
  if (!m.volume.empty()) {
    Volume v = read_nrrd(m.volume);
    st.size = v.size;
    st.labels = std::move(v.data);
  } else {
    for (std::size_t k = 0; k < m.slices.size(); ++k) {
      const std::string ext = m.slices[k].extension().string();
      ImageFile f = ext == ".png" || ext == ".PNG" ? read_png(m.slices[k]) : read_pgm(m.slices[k]);
      if (k == 0) {
        st.size = {f.image.width, f.image.height, int(m.slices.size())};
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

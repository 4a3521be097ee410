// ParaView time series: one VTK XML unstructured grid (.vtu) per mesh and frame, with the
// recorded per-point and per-cell fields (inline binary, base64), listed by a .pvd collection with their times.
// Each file is written to a temporary name and renamed when complete (io/file.hpp), and the
// collection is rewritten after every frame, so an interrupted run leaves a series that holds
// exactly the frames written whole.
#pragma once

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "sinew/io/file.hpp"
#include "sinew/io/recording.hpp"

namespace sinew::io {

namespace detail {

/// This machine's byte order, as VTK names it (the arrays are written as they are in memory).
inline const char* byte_order() {
  const std::uint16_t one = 1;
  std::uint8_t first = 0;
  std::memcpy(&first, &one, 1);
  return first == 1 ? "LittleEndian" : "BigEndian";
}

/// Base64 (RFC 4648) of `bytes`.
inline void append_base64(std::string& s, const std::uint8_t* bytes, std::size_t n) {
  static constexpr char digits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::size_t at = s.size();
  s.resize(at + 4 * ((n + 2) / 3));
  for (std::size_t i = 0; i < n; i += 3, at += 4) {
    const std::uint32_t a = bytes[i], b = i + 1 < n ? bytes[i + 1] : 0, c = i + 2 < n ? bytes[i + 2] : 0;
    const std::uint32_t w = (a << 16) | (b << 8) | c;
    s[at] = digits[(w >> 18) & 63];
    s[at + 1] = digits[(w >> 12) & 63];
    s[at + 2] = i + 1 < n ? digits[(w >> 6) & 63] : '=';
    s[at + 3] = i + 2 < n ? digits[w & 63] : '=';
  }
}

/// A DataArray in VTK's inline binary form: base64 of a UInt64 byte count, then the values
/// (in memory order, which the header's byte_order names).
template <class T>
void append_array(std::string& s, const char* type, const char* name, int components, const std::vector<T>& v) {
  s += std::string("<DataArray type=\"") + type + "\" Name=\"" + name + "\" NumberOfComponents=\"" +
       std::to_string(components) + "\" format=\"binary\">\n";
  const std::uint64_t bytes = v.size() * sizeof(T);
  std::vector<std::uint8_t> raw(sizeof bytes + bytes);
  std::memcpy(raw.data(), &bytes, sizeof bytes);
  if (bytes) std::memcpy(raw.data() + sizeof bytes, v.data(), bytes);
  append_base64(s, raw.data(), raw.size());
  s += "\n</DataArray>\n";
}

inline void append_array(std::string& s, const char* name, int components, const std::vector<float>& v) {
  append_array(s, "Float32", name, components, v);
}

/// A name fit for a file name: letters, digits, '-' and '_' kept, anything else '_'.
inline std::string file_stem(const std::string& name) {
  std::string s;
  for (char c : name) s += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_';
  return s.empty() ? std::string("mesh") : s;
}

}  // namespace detail

/// The VTK XML unstructured grid of mesh `m` at frame `f`: points, cells (VTK_TRIANGLE or
/// VTK_HEXAHEDRON, whose corner order is ShapeMatchingSkin's) and the fields velocity,
/// volume_ratio, strain and activation, on points and on cells.
inline std::string vtu_text(const MeshTopology& t, const MeshFrame& f) {
  std::string s =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"" +
      std::string(detail::byte_order()) + "\" header_type=\"UInt64\">\n<UnstructuredGrid>\n";
  s += "<Piece NumberOfPoints=\"" + std::to_string(t.points) + "\" NumberOfCells=\"" + std::to_string(t.cell_count()) +
       "\">\n";
  s += "<PointData Scalars=\"volume_ratio\" Vectors=\"velocity\">\n";
  detail::append_array(s, "velocity", 3, f.velocity);
  detail::append_array(s, "volume_ratio", 1, f.point_volume_ratio);
  detail::append_array(s, "strain", 1, f.point_strain);
  detail::append_array(s, "activation", 1, f.point_activation);
  s += "</PointData>\n<CellData Scalars=\"volume_ratio\" Vectors=\"velocity\">\n";
  detail::append_array(s, "velocity", 3, f.cell_velocity);
  detail::append_array(s, "volume_ratio", 1, f.cell_volume_ratio);
  detail::append_array(s, "strain", 1, f.cell_strain);
  detail::append_array(s, "activation", 1, f.cell_activation);
  s += "</CellData>\n<Points>\n";
  detail::append_array(s, "Points", 3, f.position);
  s += "</Points>\n<Cells>\n";
  std::vector<std::int32_t> offsets;
  for (index c = 1; c <= t.cell_count(); ++c) offsets.push_back(static_cast<std::int32_t>(c * t.cell_size));
  const std::vector<std::uint8_t> types(std::size_t(t.cell_count()), std::uint8_t(t.cell_size == 8 ? 12 : 5));
  detail::append_array(s, "Int32", "connectivity", 1, t.cells);
  detail::append_array(s, "Int32", "offsets", 1, offsets);
  detail::append_array(s, "UInt8", "types", 1, types);
  s += "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return s;
}

/// Writes a recording as a ParaView series: `pvd` (e.g. out/knee/knee_flexion.pvd) lists, per
/// frame, one part per mesh, each a .vtu in the folder `<pvd stem>_vtk` beside it. Call write()
/// after each captured frame (or once at the end); every call writes the frames not yet written.
class PvdSeries {
 public:
  explicit PvdSeries(std::filesystem::path pvd)
      : pvd_(std::move(pvd)), folder_(pvd_.parent_path() / (pvd_.stem().string() + "_vtk")) {}

  /// Writes the frames of `rec` from the first not yet written, then the collection.
  void write(const Recording& rec) {
    if (written_ == 0) std::filesystem::create_directories(folder_);
    for (; written_ < rec.frames.size(); ++written_) {
      const Frame& f = rec.frames[written_];
      char num[24];
      std::snprintf(num, sizeof num, "%05zu", written_);
      for (std::size_t m = 0; m < rec.meshes.size(); ++m) {
        const std::string file = detail::file_stem(rec.meshes[m].name) + "_" + num + ".vtu";
        const std::string text = vtu_text(rec.meshes[m], f.meshes[m]);
        write_bytes(folder_ / file, std::vector<std::uint8_t>(text.begin(), text.end()));
        char time[32];
        std::snprintf(time, sizeof time, "%.9g", f.time);
        entries_ += "<DataSet timestep=\"" + std::string(time) + "\" group=\"\" part=\"" + std::to_string(m) +
                    "\" name=\"" + detail::file_stem(rec.meshes[m].name) + "\" file=\"" +
                    (folder_.filename() / file).generic_string() + "\"/>\n";
      }
    }
    const std::string text =
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        "<Collection>\n" +
        entries_ + "</Collection>\n</VTKFile>\n";
    write_bytes(pvd_, std::vector<std::uint8_t>(text.begin(), text.end()));
  }

  const std::filesystem::path& path() const { return pvd_; }
  const std::filesystem::path& folder() const { return folder_; }
  std::size_t frames_written() const { return written_; }

 private:
  std::filesystem::path pvd_, folder_;
  std::size_t written_ = 0;
  std::string entries_;
};

}  // namespace sinew::io

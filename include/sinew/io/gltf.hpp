// glTF 2.0 binary (.glb) of a recorded run (io/recording.hpp): bones, each muscle and the skin
// as named meshes with normals and materials (the skin semi-transparent, muscles coloured by
// activation), the motion as a glTF animation that standard viewers play: bones by node
// translation and rotation, muscles and skin by morph targets, one per frame, whose weights the
// animation samples (Khronos glTF 2.0, sections 3.7.2.2 and 3.11). Written to a temporary name
// and renamed when complete.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "sinew/io/file.hpp"
#include "sinew/io/recording.hpp"

namespace sinew::io {

/// How a recording becomes a glTF file.
struct GltfOptions {
  /// Skin colour and opacity (linear RGB, alpha): the bones and muscles show through it.
  std::array<float, 4> skin_color{0.95f, 0.74f, 0.62f, 0.3f};
  std::array<float, 4> bone_color{0.92f, 0.88f, 0.78f, 1.0f};
  /// Muscle colour at activation 0 and 1; between them, linear in the activation.
  std::array<float, 3> muscle_rest{0.80f, 0.52f, 0.50f}, muscle_active{0.78f, 0.04f, 0.04f};
  /// sinew's world has z up; glTF's has y up. The root node turns one into the other.
  bool z_up = true;
};

namespace detail {

class GlbBuilder {
 public:
  /// Appends `bytes` as a buffer view (4-byte aligned); target 0 for none.
  int view(const void* data, std::size_t bytes, int target) {
    while (bin_.size() % 4) bin_.push_back(0);
    const std::size_t offset = bin_.size();
    bin_.resize(offset + bytes);
    std::memcpy(bin_.data() + offset, data, bytes);
    views_ += std::string(views_.empty() ? "" : ",") + "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
              ",\"byteLength\":" + std::to_string(bytes) +
              (target ? ",\"target\":" + std::to_string(target) : std::string()) + "}";
    return view_count_++;
  }

  /// A float accessor over its own view; `type` VEC3, VEC4 or SCALAR. With bounds, its min and max.
  int floats(const std::vector<float>& v, const char* type, int components, int target, bool bounds) {
    const int bv = view(v.data(), v.size() * sizeof(float), target);
    std::string acc = "{\"bufferView\":" + std::to_string(bv) +
                      ",\"componentType\":5126,\"count\":" + std::to_string(v.size() / std::size_t(components)) +
                      ",\"type\":\"" + type + "\"";
    if (bounds) {
      std::vector<float> lo(std::size_t(components), std::numeric_limits<float>::max()),
          hi(std::size_t(components), -std::numeric_limits<float>::max());
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::size_t c = i % std::size_t(components);
        lo[c] = std::min(lo[c], v[i]);
        hi[c] = std::max(hi[c], v[i]);
      }
      acc += ",\"min\":" + list(lo) + ",\"max\":" + list(hi);
    }
    return accessor(acc + "}");
  }

  int indices(const std::vector<std::uint32_t>& v) {
    const int bv = view(v.data(), v.size() * sizeof(std::uint32_t), 34963);
    return accessor("{\"bufferView\":" + std::to_string(bv) +
                    ",\"componentType\":5125,\"count\":" + std::to_string(v.size()) + ",\"type\":\"SCALAR\"}");
  }

  static std::string number(double x) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", x);
    return buf;
  }
  template <class C>
  static std::string list(const C& c) {
    std::string s = "[";
    for (const auto& x : c) s += (s.size() > 1 ? "," : "") + number(double(x));
    return s + "]";
  }
  static std::string quoted(const std::string& s) {
    std::string q = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') q += '\\';
      if (static_cast<unsigned char>(c) < 0x20) continue;
      q += c;
    }
    return q + "\"";
  }

  /// The .glb bytes: header, JSON chunk (padded with spaces), BIN chunk (padded with zeros).
  std::vector<std::uint8_t> glb(std::string json) {
    while (bin_.size() % 4) bin_.push_back(0);
    json.insert(json.size() - 1, ",\"buffers\":[{\"byteLength\":" + std::to_string(bin_.size()) +
                                     "}],\"bufferViews\":[" + views_ + "],\"accessors\":[" + accessors_ + "]");
    while (json.size() % 4) json += ' ';
    std::vector<std::uint8_t> out;
    auto u32 = [&](std::uint32_t x) {
      for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(x >> (8 * i)));
    };
    u32(0x46546C67), u32(2), u32(std::uint32_t(12 + 8 + json.size() + 8 + bin_.size()));
    u32(std::uint32_t(json.size())), u32(0x4E4F534A);
    out.insert(out.end(), json.begin(), json.end());
    u32(std::uint32_t(bin_.size())), u32(0x004E4942);
    out.insert(out.end(), bin_.begin(), bin_.end());
    return out;
  }

 private:
  int accessor(const std::string& a) {
    accessors_ += (accessors_.empty() ? "" : ",") + a;
    return accessor_count_++;
  }
  std::vector<std::uint8_t> bin_;
  std::string views_, accessors_;
  int view_count_ = 0, accessor_count_ = 0;
};

/// Area-weighted vertex normals of triangles `tri` over points `x` (3 floats each), unit length
/// (an isolated vertex gets +z).
inline std::vector<float> vertex_normals(const std::vector<float>& x, const std::vector<std::uint32_t>& tri) {
  std::vector<double> n(x.size(), 0.0);
  for (std::size_t t = 0; t + 2 < tri.size(); t += 3) {
    const float* a = &x[3 * tri[t]];
    const float* b = &x[3 * tri[t + 1]];
    const float* c = &x[3 * tri[t + 2]];
    const double u[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
    const double v[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
    const double w[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) n[3 * tri[t + std::size_t(k)] + std::size_t(d)] += w[d];
  }
  std::vector<float> out(x.size());
  for (std::size_t i = 0; i < n.size(); i += 3) {
    const double len = std::sqrt(n[i] * n[i] + n[i + 1] * n[i + 1] + n[i + 2] * n[i + 2]);
    for (int d = 0; d < 3; ++d)
      out[i + std::size_t(d)] = len > 0 ? float(n[i + std::size_t(d)] / len) : (d == 2 ? 1.f : 0.f);
  }
  return out;
}

/// The glTF JSON of a recording as glb_bytes builds it: its nodes, meshes, animation samplers and
/// channels as comma-separated lists, and each tissue group's nodes.
struct GltfDocument {
  std::string meshes, nodes, samplers, channels;
  std::vector<int> groups[3];  // node indices of bones, muscles, skin
  int node_count = 0, sampler_count = 0, mesh_count = 0;

  int add_node(const std::string& n) {
    nodes += (nodes.empty() ? "" : ",") + n;
    return node_count++;
  }
  int add_sampler(int input, int output) {
    samplers += std::string(samplers.empty() ? "" : ",") + "{\"input\":" + std::to_string(input) +
                ",\"output\":" + std::to_string(output) + ",\"interpolation\":\"LINEAR\"}";
    return sampler_count++;
  }
  void add_channel(int sampler, int node, const char* path) {
    channels += std::string(channels.empty() ? "" : ",") + "{\"sampler\":" + std::to_string(sampler) +
                ",\"target\":{\"node\":" + std::to_string(node) + ",\"path\":\"" + path + "\"}}";
  }
};

/// Mesh m of the recording into the document: its displayed vertices renumbered; a bone in its
/// own frame, moved by its node's rotation and translation channels; a muscle or the skin in world
/// positions with a morph target per frame after the first (and a muscle's colours by activation),
/// driven by the shared weights sampler. Its buffers are appended to b in this order: positions,
/// normals, colours, each target's, indices, then a bone's channels. A mesh without triangles adds
/// nothing.
inline void add_glb_mesh(GlbBuilder& b, GltfDocument& doc, const Recording& rec, std::size_t m, const GltfOptions& o,
                         int time_acc, int weights_sampler) {
  const std::size_t F = rec.frames.size();
  const MeshTopology& t = rec.meshes[m];
  // the vertices the displayed triangles use, renumbered
  std::vector<std::int64_t> remap(std::size_t(t.points), -1);
  std::vector<std::uint32_t> tri, used;
  for (std::int32_t i : t.surface) {
    auto& r = remap[std::size_t(i)];
    if (r < 0) r = std::int64_t(used.size()), used.push_back(std::uint32_t(i));
    tri.push_back(std::uint32_t(r));
  }
  if (tri.empty()) return;
  auto gather = [&](const std::vector<float>& all) {
    std::vector<float> v;
    for (std::uint32_t i : used)
      for (int d = 0; d < 3; ++d) v.push_back(all[3 * std::size_t(i) + std::size_t(d)]);
    return v;
  };
  auto colours = [&](const MeshFrame& f) {
    std::vector<float> c;
    for (std::uint32_t i : used) {
      const float a = std::min(1.0f, std::max(0.0f, f.point_activation[i]));
      for (int d = 0; d < 3; ++d)
        c.push_back(o.muscle_rest[std::size_t(d)] +
                    a * (o.muscle_active[std::size_t(d)] - o.muscle_rest[std::size_t(d)]));
    }
    return c;
  };
  const bool bone = t.kind == MeshKind::bone, muscle = t.kind == MeshKind::muscle;
  // bones: their own frame, moved by the node; others: world positions, morphed
  const std::vector<float> base = gather(bone ? t.local : rec.frames[0].meshes[m].position);
  const std::vector<float> normal = detail::vertex_normals(base, tri);
  std::string attributes = "{\"POSITION\":" + std::to_string(b.floats(base, "VEC3", 3, 34962, true)) +
                           ",\"NORMAL\":" + std::to_string(b.floats(normal, "VEC3", 3, 34962, false));
  std::vector<float> colour0;
  if (muscle) {
    colour0 = colours(rec.frames[0].meshes[m]);
    attributes += ",\"COLOR_0\":" + std::to_string(b.floats(colour0, "VEC3", 3, 34962, false));
  }
  attributes += "}";
  std::string targets;
  if (!bone && F > 1) {
    for (std::size_t k = 1; k < F; ++k) {
      std::vector<float> p = gather(rec.frames[k].meshes[m].position), n = detail::vertex_normals(p, tri);
      for (std::size_t i = 0; i < p.size(); ++i) p[i] -= base[i], n[i] -= normal[i];
      targets += std::string(targets.empty() ? "" : ",") +
                 "{\"POSITION\":" + std::to_string(b.floats(p, "VEC3", 3, 34962, true)) +
                 ",\"NORMAL\":" + std::to_string(b.floats(n, "VEC3", 3, 34962, false));
      if (muscle) {
        std::vector<float> c = colours(rec.frames[k].meshes[m]);
        for (std::size_t i = 0; i < c.size(); ++i) c[i] -= colour0[i];
        targets += ",\"COLOR_0\":" + std::to_string(b.floats(c, "VEC3", 3, 34962, false));
      }
      targets += "}";
    }
  }
  const int material = bone ? 0 : muscle ? 1 : 2;
  doc.meshes += std::string(doc.meshes.empty() ? "" : ",") + "{\"name\":" + GlbBuilder::quoted(t.name) +
                ",\"primitives\":[{\"attributes\":" + attributes + ",\"indices\":" + std::to_string(b.indices(tri)) +
                ",\"material\":" + std::to_string(material) + ",\"mode\":4" +
                (targets.empty() ? std::string() : ",\"targets\":[" + targets + "]") + "}]" +
                (targets.empty() ? std::string() : ",\"weights\":" + GlbBuilder::list(std::vector<float>(F - 1, 0.f))) +
                "}";
  std::string node = "{\"name\":" + GlbBuilder::quoted(t.name) + ",\"mesh\":" + std::to_string(doc.mesh_count++);
  if (bone) {
    const Frame& f0 = rec.frames[0];
    node += ",\"rotation\":" + GlbBuilder::list(f0.bone_rotation[std::size_t(t.bone)]) +
            ",\"translation\":" + GlbBuilder::list(f0.bone_translation[std::size_t(t.bone)]);
  }
  const int id = doc.add_node(node + "}");
  doc.groups[bone ? 0 : muscle ? 1 : 2].push_back(id);
  if (!targets.empty()) doc.add_channel(weights_sampler, id, "weights");
  if (bone && F > 1) {
    std::vector<float> r, tr;
    for (const Frame& f : rec.frames) {
      for (float q : f.bone_rotation[std::size_t(t.bone)]) r.push_back(q);
      for (float x : f.bone_translation[std::size_t(t.bone)]) tr.push_back(x);
    }
    doc.add_channel(doc.add_sampler(time_acc, b.floats(r, "VEC4", 4, 0, false)), id, "rotation");
    doc.add_channel(doc.add_sampler(time_acc, b.floats(tr, "VEC3", 3, 0, false)), id, "translation");
  }
}

}  // namespace detail

/// The .glb bytes of `rec`. Frames become keyframes at their times with LINEAR interpolation, so
/// a viewer shows each recorded frame at its time and blends between neighbours. Morphed meshes
/// hold one target per frame after the first (POSITION and NORMAL displacements, COLOR_0 for
/// muscles), so the size grows as frames x vertices x 24 to 36 bytes (docs/model.md, "The
/// animation file"); choose the frame interval with frame_interval(). Throws InvalidInput for a
/// recording without frames.
inline std::vector<std::uint8_t> glb_bytes(const Recording& rec, const GltfOptions& o = {}) {
  using detail::GlbBuilder;
  sinew::detail::require(!rec.frames.empty(), "glb_bytes: the recording has no frames");
  GlbBuilder b;
  detail::GltfDocument doc;
  const std::size_t F = rec.frames.size();
  std::vector<float> times;
  for (const Frame& f : rec.frames) times.push_back(float(f.time));
  for (std::size_t k = 1; k < F; ++k)
    sinew::detail::require(times[k] > times[k - 1], "glb_bytes: frame times must increase");
  const int time_acc = F > 1 ? b.floats(times, "SCALAR", 1, 0, true) : -1;
  // the weights of frame k: target k - 1 at 1, the rest 0 (frame 0 is the base mesh)
  int weights_acc = -1;
  if (F > 1) {
    std::vector<float> w(F * (F - 1), 0.0f);
    for (std::size_t k = 1; k < F; ++k) w[k * (F - 1) + (k - 1)] = 1.0f;
    weights_acc = b.floats(w, "SCALAR", 1, 0, false);
  }
  const int weights_sampler = F > 1 ? doc.add_sampler(time_acc, weights_acc) : -1;
  for (std::size_t m = 0; m < rec.meshes.size(); ++m)
    detail::add_glb_mesh(b, doc, rec, m, o, time_acc, weights_sampler);
  // group nodes (a viewer hides a tissue group by its node), under a root that turns z up to y up
  const char* group_names[3] = {"bones", "muscles", "skin"};
  std::vector<int> root_children;
  for (int g = 0; g < 3; ++g) {
    if (doc.groups[g].empty()) continue;
    root_children.push_back(doc.add_node("{\"name\":\"" + std::string(group_names[g]) +
                                         "\",\"children\":" + GlbBuilder::list(doc.groups[g]) + "}"));
  }
  const int root = doc.add_node("{\"name\":\"sinew\",\"children\":" + GlbBuilder::list(root_children) +
                                (o.z_up ? ",\"rotation\":[-0.707106781,0,0,0.707106781]" : "") + "}");
  const auto rgba = [](const std::array<float, 4>& c) { return GlbBuilder::list(c); };
  std::string json =
      "{\"asset\":{\"version\":\"2.0\",\"generator\":\"sinew io::glb_bytes\"},\"scene\":0,"
      "\"scenes\":[{\"name\":\"sinew\",\"nodes\":[" +
      std::to_string(root) + "]}],\"nodes\":[" + doc.nodes + "],\"meshes\":[" + doc.meshes +
      "],\"materials\":["
      "{\"name\":\"bone\",\"pbrMetallicRoughness\":{\"baseColorFactor\":" +
      rgba(o.bone_color) +
      ",\"metallicFactor\":0,\"roughnessFactor\":0.6}},"
      "{\"name\":\"muscle\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,1,1,1],"
      "\"metallicFactor\":0,\"roughnessFactor\":0.5}},"
      "{\"name\":\"skin\",\"pbrMetallicRoughness\":{\"baseColorFactor\":" +
      rgba(o.skin_color) +
      ",\"metallicFactor\":0,\"roughnessFactor\":0.7},\"alphaMode\":\"BLEND\",\"doubleSided\":true}]";
  if (!doc.channels.empty())
    json +=
        ",\"animations\":[{\"name\":\"run\",\"samplers\":[" + doc.samplers + "],\"channels\":[" + doc.channels + "]}]";
  json += "}";
  return b.glb(std::move(json));
}

/// Writes `rec` to `path` as a .glb (by a temporary name, renamed when complete).
inline void write_glb(const std::filesystem::path& path, const Recording& rec, const GltfOptions& o = {}) {
  write_bytes(path, glb_bytes(rec, o));
}

}  // namespace sinew::io

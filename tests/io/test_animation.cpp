// The animation output: display surfaces (lattice boundary, outer skin, tubes) face outwards and
// enclose the right volume; the recorded fields are the quantities they name; the glTF and VTK
// files hold what was recorded; the ParaView series lists only whole frames. The files' validity
// against the Khronos validator, an independent VTK reader and the browser viewer are checked by
// the ctest tests of tests/io/CMakeLists (validate.mjs, check_vtk.py, e2e.mjs).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Matrix<S, 3, 1>;
namespace fs = std::filesystem;

/// Signed volume enclosed by triangles (divergence theorem): positive when they face outwards.
template <class P>
S enclosed_volume(const std::vector<std::int32_t>& tri, P point) {
  S v = 0;
  for (std::size_t t = 0; t + 2 < tri.size(); t += 3)
    v += point(tri[t]).dot(point(tri[t + 1]).cross(point(tri[t + 2]))) / 6;
  return v;
}

/// RFC 4648 base64 decoding, written apart from the encoder.
std::vector<std::uint8_t> unbase64(const std::string& s) {
  const std::string digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const auto d = digits.find(c);
    if (d == std::string::npos) continue;  // '=' and line breaks
    acc = (acc << 6) | std::uint32_t(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(std::uint8_t(acc >> bits));
    }
  }
  return out;
}

/// The values of the DataArray named `name` in a .vtu text (after its UInt64 byte count).
template <class T>
std::vector<T> vtu_array(const std::string& text, const std::string& name, std::size_t from = 0) {
  const std::size_t at = text.find("Name=\"" + name + "\"", from);
  REQUIRE(at != std::string::npos);
  const std::size_t open = text.find('>', at) + 1, close = text.find("</DataArray>", open);
  const std::vector<std::uint8_t> raw = unbase64(text.substr(open, close - open));
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, raw.data(), sizeof bytes);
  REQUIRE(raw.size() == sizeof bytes + bytes);
  std::vector<T> v(bytes / sizeof(T));
  std::memcpy(v.data(), raw.data() + sizeof bytes, bytes);
  return v;
}

sinew::model::KneeModel<S> small_model(sinew::io::SliceStack& st) {
  sinew::model::PhantomOptions po;
  po.pixel = 0.002;
  po.slice_spacing = 0.01;
  st = sinew::model::leg_phantom(po);
  sinew::model::SliceModelOptions<S> o;
  o.fat.rays = 12;
  o.fat.ring_spacing = 0.03;
  return sinew::model::knee_model_from_slices<S>(st, {}, o);
}

}  // namespace

TEST_CASE("Animation: the boundary of a box lattice is the box's surface, facing out", "[io][animation]") {
  const sinew::SkinSpec<S> box = sinew::model::box_lattice<S>(3, 4, 3, 0.1, 1, 0, 1);
  const std::vector<std::int32_t> tri = sinew::io::detail::boundary_triangles(box);
  // 2 x 3 x 2 cells: 2 (2*3 + 3*2 + 2*2) = 32 boundary quads, two triangles each
  CHECK(tri.size() == 3u * 64u);
  CHECK(enclosed_volume(tri, [&](std::int32_t i) { return box.points[std::size_t(i)]; }) ==
        Approx(0.2 * 0.3 * 0.2).epsilon(1e-12));
}

TEST_CASE("Animation: a layered lattice's skin surface is its outer layer, facing out", "[io][animation]") {
  const int K = 8;
  std::vector<std::vector<vec3>> inner(3), outer(3);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < K; ++k) {
      const S th = 2 * M_PI * k / K;
      inner[std::size_t(r)].push_back(vec3(std::cos(th), std::sin(th), -r));
      outer[std::size_t(r)].push_back(vec3(2 * std::cos(th), 2 * std::sin(th), -r));
    }
  const sinew::SkinSpec<S> s = sinew::model::layered_lattice<S>(inner, outer, 2);
  REQUIRE(s.surface.size() == 2u * K);
  for (const auto& q : s.surface) {
    vec3 c = vec3::Zero();
    for (sinew::index i : q) {
      CHECK(s.points[std::size_t(i)].head<2>().norm() == Approx(2));  // on the outer layer
      c += s.points[std::size_t(i)] / 4;
    }
    const vec3 n = (s.points[std::size_t(q[2])] - s.points[std::size_t(q[0])])
                       .cross(s.points[std::size_t(q[3])] - s.points[std::size_t(q[1])]);
    CHECK(n.dot(vec3(c.x(), c.y(), 0)) > 0);  // counter-clockwise seen from outside
  }
}

TEST_CASE("Animation: a tube is closed and faces out, whichever way its rings run", "[io][animation]") {
  // a square prism of side 1 and length 2: volume 2
  std::vector<std::vector<vec3>> rings;
  for (const S z : {0.0, -1.0, -2.0}) rings.push_back({vec3(0, 0, z), vec3(1, 0, z), vec3(1, 1, z), vec3(0, 1, z)});
  for (int flip = 0; flip < 2; ++flip) {
    if (flip)
      for (auto& r : rings) std::reverse(r.begin(), r.end());
    const sinew::io::BoneMesh<S> m = sinew::model::tube_mesh(rings);
    CHECK(m.vertices.size() == 3u * 4u + 2u);
    CHECK(m.triangles.size() == 2u * 2u * 4u + 2u * 4u);
    std::vector<std::int32_t> tri;
    for (const auto& t : m.triangles)
      for (sinew::index i : t) tri.push_back(std::int32_t(i));
    CHECK(enclosed_volume(tri, [&](std::int32_t i) { return m.vertices[std::size_t(i)]; }) == Approx(2).epsilon(1e-12));
  }
  CHECK_THROWS_AS(sinew::model::tube_mesh<S>({rings[0]}), sinew::InvalidInput);
}

TEST_CASE("Animation: an element's strain is the Green-Lagrange strain of its affine fit", "[io][animation]") {
  std::array<vec3, 8> rest;
  const sinew::SkinSpec<S> cube = sinew::model::box_lattice<S>(2, 2, 2, 1, 1, 0, 1);
  for (int l = 0; l < 8; ++l) rest[std::size_t(l)] = cube.points[std::size_t(cube.elements[0][std::size_t(l)])];
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, vec3(1, 2, 3).normalized()).toRotationMatrix();
  auto mapped = [&](const Eigen::Matrix3d& F) {
    std::array<vec3, 8> x;
    for (int l = 0; l < 8; ++l) x[std::size_t(l)] = F * rest[std::size_t(l)] + vec3(0.3, -0.2, 5);
    return x;
  };
  using sinew::io::detail::element_strain;
  CHECK(element_strain(rest, mapped(Eigen::Matrix3d::Identity())) == Approx(0).margin(1e-14));
  CHECK(element_strain(rest, mapped(R)) == Approx(0).margin(1e-12));
  // stretch 1.2 along x: E = diag((1.2^2 - 1) / 2, 0, 0), norm 0.22, unchanged by a rotation after it
  const Eigen::Matrix3d U = Eigen::Vector3d(1.2, 1, 1).asDiagonal();
  CHECK(element_strain(rest, mapped(U)) == Approx(0.22).epsilon(1e-12));
  CHECK(element_strain(rest, mapped(R * U)) == Approx(0.22).epsilon(1e-12));
}

TEST_CASE("Animation: base64 and the frame interval", "[io][animation]") {
  auto b64 = [](const std::string& s) {
    std::string out;
    sinew::io::detail::append_base64(out, reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
    return out;
  };
  // RFC 4648, section 10
  CHECK(b64("") == "");
  CHECK(b64("f") == "Zg==");
  CHECK(b64("fo") == "Zm8=");
  CHECK(b64("foo") == "Zm9v");
  CHECK(b64("foobar") == "Zm9vYmFy");
  CHECK(sinew::io::frame_interval(3, 30, 300) == Approx(1.0 / 30));
  CHECK(sinew::io::frame_interval(20, 30, 300) == Approx(20.0 / 299));
  CHECK_THROWS_AS(sinew::io::frame_interval(3, 0, 300), sinew::InvalidInput);
  CHECK_THROWS_AS(sinew::io::frame_interval(3, 30, 1), sinew::InvalidInput);
}

TEST_CASE("Animation: the recorded fields of the knee are the quantities they name", "[io][animation]") {
  sinew::io::SliceStack st;
  const auto model = small_model(st);
  sinew::SceneOptions<S> so;
  so.dt = 6e-4;
  sinew::Scene<sinew::SemiImplicitEuler, sinew::ClosestPointProjection, sinew::Serial, sinew::SpringMuscle<S>,
               sinew::ShapeMatchingSkin<S>>
      scene(model.skeleton, so, model.muscles, model.fat);
  sinew::io::Recorder<S> rec(sinew::model::bone_meshes_from_slices<S>(st, model.skeleton));
  auto& m = scene.tissue<0>();
  rec.capture(scene);
  for (int s = 0; s < 1500; ++s) {
    for (sinew::index f : {0, 1}) m.set_activation(f, sinew::model::flexor_activation(scene.time(), 0.85));
    scene.step();
  }
  rec.capture(scene);
  const sinew::io::Recording& r = rec.recording();
  // bones (femur, tibia, fibula, patella), the six muscles, the fat
  REQUIRE(r.meshes.size() == 4u + 6u + 1u);
  CHECK(r.meshes[0].name == "femur");
  CHECK(r.meshes[4].name == "biceps_femoris_long");
  CHECK(r.meshes[10].kind == sinew::io::MeshKind::skin);
  REQUIRE(r.frames.size() == 2u);
  const sinew::io::Frame& f = r.frames[1];
  CHECK(f.time == Approx(1500 * 6e-4));
  const auto poses = scene.current_poses();

  SECTION("bones move rigidly with their skeleton bone") {
    for (std::size_t b = 0; b < 4; ++b) {
      const sinew::io::MeshTopology& t = r.meshes[b];
      const auto& pose = poses[std::size_t(t.bone)];
      for (sinew::index p = 0; p < t.points; p += 7) {
        const vec3 local(t.local[std::size_t(3 * p)], t.local[std::size_t(3 * p + 1)], t.local[std::size_t(3 * p + 2)]);
        const vec3 w = pose.point(local), v = pose.point_velocity(w);
        for (int d = 0; d < 3; ++d) {
          CHECK(f.meshes[b].position[std::size_t(3 * p + d)] == Approx(w[d]).margin(1e-6));
          CHECK(f.meshes[b].velocity[std::size_t(3 * p + d)] == Approx(v[d]).margin(1e-5));
        }
      }
    }
    // the tibia rides on the shank, which has turned by the knee angle
    const sinew::index knee = scene.skeleton().joint_index(sinew::model::LegNames::knee);
    const auto& q = f.bone_rotation[std::size_t(r.meshes[1].bone)];
    CHECK(2 * std::acos(std::min(1.0, std::abs(double(q[3])))) == Approx(scene.joint_angle(knee)).margin(1e-5));
  }

  SECTION("muscles: stretch of each segment, the muscle's volume ratio, its activation") {
    const auto x = scene.positions<0>();
    const auto v = scene.velocities<0>();
    const sinew::MuscleSurface<S>& surf = *m.surface();
    for (sinew::index mu = 0; mu < surf.muscle_count(); ++mu) {
      const sinew::io::MeshFrame& mf = f.meshes[std::size_t(4 + mu)];
      const sinew::index n = surf.chain(mu).segments, K = surf.ring_vertices(mu), first = surf.chain(mu).first;
      CHECK(r.meshes[std::size_t(4 + mu)].points == (n + 1) * K + 2);
      CHECK(mf.cell_volume_ratio[0] == Approx(surf.volume(mu) / surf.rest_volume(mu)).epsilon(1e-6));
      CHECK(mf.point_activation[0] == Approx(m.activation(mu)).epsilon(1e-6));
      const S l0 = m.rest_length(mu) / S(n);
      auto stretch = [&](sinew::index j) { return (x.get(first + j + 1) - x.get(first + j)).norm() / l0 - 1; };
      // ring 2 lies between segments 1 and 2; ring 0 ends segment 0
      CHECK(mf.point_strain[std::size_t(2 * K)] == Approx((stretch(1) + stretch(2)) / 2).margin(1e-6));
      CHECK(mf.point_strain[0] == Approx(stretch(0)).margin(1e-6));
      // the whole muscle's strain is the sum of its segments' stretch over n: its length's
      S mean = 0;
      for (sinew::index j = 0; j < n; ++j) mean += stretch(j) / S(n);
      CHECK(mean == Approx(m.length(x, mu) / m.rest_length(mu) - 1).margin(1e-9));
      CHECK(mf.velocity[std::size_t(3 * (K + 1) + 1)] == Approx(v.get(first + 1).y()).margin(1e-6));  // ring 1
    }
    CHECK(f.meshes[4].point_activation[0] > 0.5f);   // the flexors are active
    CHECK(f.meshes[6].point_activation[0] == 0.0f);  // the quadriceps are not
  }

  SECTION("fat: each element's volume ratio and the skin's worst one") {
    const sinew::io::MeshFrame& mf = f.meshes[10];
    const auto x = scene.positions<1>();
    const sinew::SkinSpec<S>& spec = scene.tissue<1>().spec();
    REQUIRE(mf.cell_volume_ratio.size() == spec.elements.size());
    float worst = 1e30f;
    for (std::size_t e = 0; e < spec.elements.size(); ++e) {
      std::array<vec3, 8> now, rest;
      for (int l = 0; l < 8; ++l) {
        now[std::size_t(l)] = x.get(spec.elements[e][std::size_t(l)]);
        rest[std::size_t(l)] = spec.points[std::size_t(spec.elements[e][std::size_t(l)])];
      }
      CHECK(mf.cell_volume_ratio[e] ==
            Approx(sinew::geometry::hex_volume<S>(now.data()) / sinew::geometry::hex_volume<S>(rest.data()))
                .epsilon(1e-6));
      worst = std::min(worst, mf.cell_volume_ratio[e]);
    }
    CHECK(worst == Approx(scene.tissue<1>().quality(x).worst_volume_ratio).epsilon(1e-6));
    CHECK(*std::max_element(mf.cell_strain.begin(), mf.cell_strain.end()) > 0.01f);  // the knee bent
    // the display surface is the outer layer: 12 rays x (rings - 1) quads
    CHECK(r.meshes[10].surface.size() == 6u * spec.surface.size());
  }

  SECTION("the .vtu holds the recorded points, cells and fields") {
    const std::string text = sinew::io::vtu_text(r.meshes[10], f.meshes[10]);
    CHECK_THAT(text, Catch::Contains("NumberOfPoints=\"" + std::to_string(r.meshes[10].points) + "\""));
    CHECK(vtu_array<float>(text, "Points") == f.meshes[10].position);
    CHECK(vtu_array<std::int32_t>(text, "connectivity") == r.meshes[10].cells);
    CHECK(vtu_array<std::uint8_t>(text, "types") ==
          std::vector<std::uint8_t>(r.meshes[10].cells.size() / 8, 12));  // VTK_HEXAHEDRON
    const std::size_t cells = text.find("<CellData");
    CHECK(vtu_array<float>(text, "volume_ratio", cells) == f.meshes[10].cell_volume_ratio);
    CHECK(vtu_array<float>(text, "velocity") == f.meshes[10].velocity);
  }

  SECTION("the .glb: header, chunks, a morph target per frame after the first") {
    const std::vector<std::uint8_t> glb = sinew::io::glb_bytes(r);
    auto u32 = [&](std::size_t at) {
      std::uint32_t x = 0;
      std::memcpy(&x, glb.data() + at, 4);
      return x;
    };
    CHECK(u32(0) == 0x46546C67u);  // "glTF"
    CHECK(u32(4) == 2u);
    CHECK(u32(8) == glb.size());
    const std::uint32_t json_len = u32(12);
    CHECK(json_len % 4 == 0);
    CHECK(u32(16) == 0x4E4F534Au);                 // JSON
    CHECK(u32(20 + json_len + 4) == 0x004E4942u);  // BIN
    CHECK(20 + json_len + 8 + u32(20 + json_len) == glb.size());
    const std::string json(glb.begin() + 20, glb.begin() + 20 + json_len);
    for (const auto& t : r.meshes) CHECK_THAT(json, Catch::Contains("\"name\":\"" + t.name + "\""));
    for (const char* g : {"\"bones\"", "\"muscles\"", "\"skin\"", "\"animations\"", "\"alphaMode\":\"BLEND\""})
      CHECK_THAT(json, Catch::Contains(g));
    // 7 morphed meshes (6 muscles, the fat) of one target each; 4 bones moved by their nodes
    std::size_t targets = 0;
    for (std::size_t at = json.find("\"targets\""); at != std::string::npos; at = json.find("\"targets\"", at + 1))
      ++targets;
    CHECK(targets == 7u);
    CHECK_THROWS_AS(sinew::io::glb_bytes(sinew::io::Recording{}), sinew::InvalidInput);
  }
}

TEST_CASE("Animation: the ParaView series lists whole frames only, and leaves no partial file", "[io][animation]") {
  sinew::io::SliceStack st;
  const auto model = small_model(st);
  sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>,
               sinew::ShapeMatchingSkin<S>>
      scene(model.skeleton, sinew::SceneOptions<S>{}, model.muscles, model.fat);
  const fs::path dir = fs::temp_directory_path() / "sinew_test_animation";
  fs::remove_all(dir);
  fs::create_directories(dir);
  sinew::io::Recorder<S> rec;
  sinew::io::PvdSeries series(dir / "run.pvd");
  auto listed = [&]() {
    std::ifstream in(series.path());
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    std::vector<std::string> files;
    for (std::size_t at = text.find("file=\""); at != std::string::npos; at = text.find("file=\"", at + 1))
      files.push_back(text.substr(at + 6, text.find('"', at + 6) - at - 6));
    return files;
  };
  for (int frame = 0; frame < 3; ++frame) {
    rec.capture(scene);
    series.write(rec.recording());
    const std::vector<std::string> files = listed();
    CHECK(files.size() == std::size_t(frame + 1) * rec.recording().meshes.size());
    for (const std::string& file : files) CHECK(fs::exists(dir / file));
    scene.advance(0.01);
  }
  CHECK(series.frames_written() == 3u);
  for (const auto& e : fs::recursive_directory_iterator(dir)) CHECK(e.path().extension() != ".partial");
  fs::remove_all(dir);
}

// NIfTI-1 label maps: every label type and both byte orders read back what was written, a
// volume in a manifest keeps the NRRD volumes' voxel order, its pixdim is checked against the
// manifest's spacing, and every bad header fails with an error that names the file and the byte.
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/io/nifti.hpp>
#include <sinew/io/slice_stack.hpp>

#if defined(SINEW_WITH_ZLIB)
#include "../support/gzip.hpp"
#endif

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;
using Catch::Matchers::Contains;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sinew_test_nifti_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

/// A header as nibabel writes one (nifti1.h's offsets), for a 4 x 3 x 2 volume of `datatype`
/// (bitpix `bits`), in either byte order, voxels from 352.
struct Header {
  Bytes b = Bytes(352, 0);
  bool big = false;
  void put(std::size_t at, std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) b[at + std::size_t(big ? n - 1 - i : i)] = std::uint8_t(v >> (8 * i));
  }
  void put_f32(std::size_t at, float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    put(at, u, 4);
  }
  Header(int datatype, int bits, bool big_endian = false) : big(big_endian) {
    put(0, 348, 4);
    put(40, 3, 2), put(42, 4, 2), put(44, 3, 2), put(46, 2, 2);
    for (int d = 4; d < 8; ++d) put(40 + 2 * std::size_t(d), 1, 2);
    put(70, std::uint64_t(datatype), 2), put(72, std::uint64_t(bits), 2);
    put_f32(76, 1), put_f32(80, 1), put_f32(84, 1), put_f32(88, 2.5f);
    put_f32(108, 352);
    put_f32(112, std::numeric_limits<float>::quiet_NaN()), put_f32(116, std::numeric_limits<float>::quiet_NaN());
    b[123] = 2 | 8;  // mm, seconds
    std::memcpy(b.data() + 344, "n+1\0", 4);
  }
};

/// The 24 labels of the 4 x 3 x 2 volume: voxel (i, j, k) holds 10 k + 4 j + i.
std::uint8_t label(std::size_t n) { return std::uint8_t(10 * (n / 12) + n % 12); }

/// A file of the header and the 24 labels, each as `n`-byte values in the header's byte order.
Bytes file_of(Header h, int n) {
  for (std::size_t v = 0; v < 24; ++v) {
    h.b.resize(h.b.size() + std::size_t(n));
    h.put(h.b.size() - std::size_t(n), label(v), n);
  }
  return h.b;
}

Bytes labels_of(const sinew::io::Volume& v) { return v.data; }

Bytes expected() {
  Bytes e;
  for (std::size_t v = 0; v < 24; ++v) e.push_back(label(v));
  return e;
}

}  // namespace

TEST_CASE("NIfTI: every integer label type, in both byte orders, reads back its labels", "[io]") {
  const struct {
    int code, bytes;
  } types[] = {{2, 1}, {256, 1}, {4, 2}, {512, 2}, {8, 4}, {768, 4}, {1024, 8}, {1280, 8}};
  for (const auto& t : types)
    for (bool big : {false, true}) {
      CAPTURE(t.code, big);
      const sinew::io::Volume v = sinew::io::parse_nifti(file_of(Header(t.code, 8 * t.bytes, big), t.bytes), "a.nii");
      CHECK(v.size == std::array<int, 3>{4, 3, 2});
      CHECK(labels_of(v) == expected());
      CHECK(v.data_offset == 352);
      // pixdim 1 x 1 x 2.5 in mm
      CHECK(v.spacing[0] == Approx(0.001).epsilon(1e-7));
      CHECK(v.spacing[2] == Approx(0.0025).epsilon(1e-7));
    }
}

TEST_CASE("NIfTI: float labels are read where they are whole numbers from 0 to 255", "[io]") {
  for (bool big : {false, true}) {
    Header h(16, 32, big);
    Bytes f = h.b;
    for (std::size_t v = 0; v < 24; ++v) {
      h.b.assign(4, 0);
      h.put_f32(0, float(label(v)));
      f.insert(f.end(), h.b.begin(), h.b.end());
    }
    CHECK(labels_of(sinew::io::parse_nifti(f, "f.nii")) == expected());
    // voxel (1, 2, 1) = index 1 + 4 * 2 + 12 = 21 holds 3.5
    h.b.assign(4, 0);
    h.put_f32(0, 3.5f);
    std::copy(h.b.begin(), h.b.end(), f.begin() + 352 + 4 * 21);
    CHECK_THROWS_WITH(sinew::io::parse_nifti(f, "f.nii"),
                      Contains("f.nii: voxel (1, 2, 1) at byte 436 is 3.5 (float32); labels are whole numbers"));
  }
}

TEST_CASE("NIfTI: values outside 0 to 255 are refused, naming the voxel", "[io]") {
  Header h(4, 16);
  Bytes f = file_of(h, 2);
  f[352 + 2 * 5] = 0x00, f[352 + 2 * 5 + 1] = 0x01;  // voxel 5 = (1, 1, 0): 256
  CHECK_THROWS_WITH(sinew::io::parse_nifti(f, "i.nii"), Contains("voxel (1, 1, 0) at byte 362 is 256 (int16)"));
  f[352 + 2 * 5] = 0xff, f[352 + 2 * 5 + 1] = 0xff;  // -1
  CHECK_THROWS_WITH(sinew::io::parse_nifti(f, "i.nii"), Contains("is -1 (int16)"));
  Bytes u = file_of(Header(1280, 64), 8);
  u[352 + 8 * 23 + 7] = 0x80;  // the last voxel: 2^63 + its label
  CHECK_THROWS_WITH(sinew::io::parse_nifti(u, "u.nii"),
                    Contains("voxel (3, 2, 1)") && Contains("9223372036854775829 (uint64)"));
}

TEST_CASE("NIfTI: each bad header field is refused with its byte offset", "[io]") {
  const Bytes good = file_of(Header(2, 8), 1);
  auto fails = [&](const std::function<void(Header&)>& change, const std::string& message, int bytes = 1) {
    Header h(2, 8);
    change(h);
    CHECK_THROWS_WITH(sinew::io::parse_nifti(file_of(h, bytes), "x.nii"), Contains("x.nii: " + message));
  };
  CHECK_THROWS_WITH(sinew::io::parse_nifti(Bytes(good.begin(), good.begin() + 300), "x.nii"),
                    Contains("x.nii: truncated: a NIfTI-1 header is 348 bytes, the file has 300"));
  fails([](Header& h) { h.put(0, 540, 4); }, "byte 0: a NIfTI-2 header");
  fails([](Header& h) { h.put(0, 349, 4); }, "byte 0: not a NIfTI-1 file (sizeof_hdr is 349, not 348)");
  fails([](Header& h) { std::memcpy(h.b.data() + 344, "ni1\0", 4); }, "byte 344: magic 'ni1'");
  fails([](Header& h) { std::memcpy(h.b.data() + 344, "n+2\0", 4); }, "byte 344: the magic is not 'n+1'");
  fails([](Header& h) { h.put(40, 2, 2); }, "byte 40: dim[0] is 2; a label map has 3 dimensions");
  fails([](Header& h) { h.put(40, 4, 2), h.put(48, 5, 2); }, "byte 48: dim[4] is 5; one 3D label map is read");
  fails([](Header& h) { h.put(44, 0, 2); }, "byte 44: dim[2] is 0; sizes must be positive");
  fails([](Header& h) { h.put(46, 0xffff, 2); }, "byte 46: dim[3] is -1");
  fails([](Header& h) { h.put(70, 32, 2), h.put(72, 64, 2); }, "byte 70: datatype 32 is not a label type", 8);
  fails([](Header& h) { h.put(72, 16, 2); }, "byte 72: bitpix 16 does not match datatype uint8 (8 bits)");
  fails([](Header& h) { h.put_f32(112, 2); }, "byte 112: the header scales the values (scl_slope 2");
  fails([](Header& h) { h.put_f32(112, 1), h.put_f32(116, 3); },
        "byte 112: the header scales the values (scl_slope 1, scl_inter 3)");
  fails([](Header& h) { h.put_f32(108, 348); }, "byte 108: vox_offset 348 is not a whole number of bytes from 352");
  fails([](Header& h) { h.put_f32(108, 352.5f); }, "byte 108: vox_offset 352.5");
  fails([](Header& h) { h.b[123] = 4; }, "byte 123: xyzt_units' spatial code 4 is not a unit of length");
  fails([](Header& h) { h.put_f32(84, -1); }, "byte 84: pixdim[2] is -1; a voxel's size must be positive");
  // no unit: pixdim is not read, and the volume gives no spacing
  Header h(2, 8);
  h.b[123] = 0;
  h.put_f32(84, -1);
  CHECK(sinew::io::parse_nifti(file_of(h, 1), "x.nii").spacing == std::array<double, 3>{0, 0, 0});
  // data: short, or longer than the dimensions
  CHECK_THROWS_WITH(sinew::io::parse_nifti(Bytes(good.begin(), good.end() - 1), "x.nii"),
                    Contains("x.nii: truncated: 4 x 3 x 2 voxels need 24 bytes from vox_offset 352, the file has 23"));
  Bytes longer = good;
  longer.push_back(0);
  CHECK_THROWS_WITH(sinew::io::parse_nifti(longer, "x.nii"), Contains("x.nii: 1 bytes follow the 24 bytes of voxels"));
  // extensions between the header and vox_offset are skipped
  Header ext(2, 8);
  ext.put_f32(108, 368);
  ext.b.resize(368, 0);
  CHECK(labels_of(sinew::io::parse_nifti(file_of(ext, 1), "x.nii")) == expected());
}

TEST_CASE("NIfTI: more voxels than the limit are refused before anything is allocated", "[io]") {
  Header h(2, 8);
  h.put(42, 30000, 2), h.put(44, 30000, 2), h.put(46, 30000, 2);
  CHECK_THROWS_WITH(sinew::io::parse_nifti(h.b, "big.nii"),
                    Contains("big.nii: byte 42: 30000 x 30000 x 30000 voxels, more than the 2147483648"));
}

#if defined(SINEW_WITH_ZLIB)
TEST_CASE("NIfTI: a .nii.gz inflates to its header and voxels, and a broken one is refused", "[io]") {
  const Bytes file = file_of(Header(4, 16), 2);
  CHECK(labels_of(sinew::io::parse_nifti(sinew::test::gzip(file), "a.nii.gz")) == expected());
  Bytes cut = sinew::test::gzip(file);
  cut.resize(cut.size() - 12);
  CHECK_THROWS_WITH(sinew::io::parse_nifti(cut, "a.nii.gz"), Contains("a.nii.gz: corrupt or truncated gzip data"));
  CHECK_THROWS_WITH(sinew::io::parse_nifti(sinew::test::gzip(Bytes(file.begin(), file.begin() + 200)), "a.nii.gz"),
                    Contains("a.nii.gz: (inflated) truncated: a NIfTI-1 header is 348 bytes, the file has 200"));
  // a header that declares far more voxels than the stream can hold
  Header big(2, 8);
  big.put(42, 20000, 2), big.put(44, 20000, 2), big.put(46, 5, 2);
  CHECK_THROWS_WITH(sinew::io::parse_nifti(sinew::test::gzip(big.b), "a.nii.gz"),
                    Contains("a.nii.gz: (inflated) the header declares 2000000352 bytes, more than the"));
}
#endif

TEST_CASE("NIfTI: a manifest's volume keeps the NRRD voxel order, and its pixdim must match the spacing", "[io]") {
  const fs::path dir = scratch("stack");
  sinew::io::Volume v;
  v.size = {6, 5, 3};
  v.data.assign(90, 10);
  v.data[0] = 4, v.data[2 * 30 + 2 * 6 + 3] = 1;  // (0, 0, 0) muscle, (3, 2, 2) bone
  const std::string labels = "label 0 background\nlabel 1 bone femur\nlabel 4 muscle vastus_lateralis\nlabel 10 fat\n";
  sinew::io::write_nifti(dir / "leg.nii", v, {0.001, 0.001, 0.005});
  std::ofstream(dir / "m.txt") << "sinew-slices 1\nspacing 0.001 0.001 0.005\n" + labels + "volume leg.nii\n";
  const sinew::io::SliceStack st = sinew::io::load_slice_stack(dir / "m.txt");
  CHECK(st.size == v.size);
  CHECK(st.at(0, 0, 0) == 4);
  CHECK(st.at(3, 2, 2) == 1);
  CHECK(st.labels == v.data);
  // within 1 %: read; 2 % off along z: refused, naming both
  std::ofstream(dir / "m.txt") << "sinew-slices 1\nspacing 0.001 0.001 0.00496\n" + labels + "volume leg.nii\n";
  CHECK_NOTHROW(sinew::io::load_slice_stack(dir / "m.txt"));
  std::ofstream(dir / "m.txt") << "sinew-slices 1\nspacing 0.001 0.001 0.0049\n" + labels + "volume leg.nii\n";
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"),
                    Contains("leg.nii: the header's voxel size 0.001 x 0.001 x 0.005 m (pixdim by xyzt_units) "
                             "disagrees with the manifest's spacing 0.001 0.001 0.0049 m") &&
                        Contains("2.04082 % along z, more than 1 %"));
  std::ofstream(dir / "m.txt") << "sinew-slices 1\nspacing 0.002 0.001 0.005\n" + labels + "volume leg.nii\n";
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("by 50 % along x, more than 1 %"));
  CHECK(sinew::io::is_nifti_path("a/B.NII.GZ"));
  CHECK(sinew::io::is_nifti_path("leg.nii"));
  CHECK_FALSE(sinew::io::is_nifti_path("leg.nrrd"));
  CHECK_FALSE(sinew::io::is_nifti_path(".nii"));
}

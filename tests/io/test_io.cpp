// The slice-stack loader: PGM, PNG and NRRD read back what was written, and every bad input fails
// with an error that names the file and the line or byte offset.
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#if defined(SINEW_WITH_ZLIB)
#include <zlib.h>
#endif
#if defined(SINEW_WITH_PNG)
#include <png.h>
#endif

#include <catch2/catch.hpp>
#include <sinew/io/slice_stack.hpp>

namespace {

namespace fs = std::filesystem;
using Catch::Matchers::Contains;

/// A fresh folder under the system's temporary folder.
fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sinew_test_io_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// A w x h slice: label 1 (bone) in the middle pixel, 4 (muscle) at (0, 0), 10 (fat) elsewhere.
sinew::io::Image slice(int w, int h) {
  sinew::io::Image im;
  im.width = w, im.height = h;
  im.pixels.assign(std::size_t(w * h), 10);
  im.pixels[std::size_t((h / 2) * w + w / 2)] = 1;
  im.pixels[0] = 4;
  return im;
}

const std::string labels = "label 0 background\nlabel 1 bone femur\nlabel 4 muscle vastus_lateralis\nlabel 10 fat\n";

/// A stack of `n` 6 x 5 slices and its manifest (spacing line 2); returns the manifest's path.
fs::path stack(const fs::path& dir, int n, const std::string& spacing = "spacing 0.001 0.001 0.005") {
  std::string m = "sinew-slices 1\n" + spacing + "\n" + labels;
  for (int k = 0; k < n; ++k) {
    const std::string name = "s" + std::to_string(k) + ".pgm";
    sinew::io::write_pgm(dir / name, slice(6, 5));
    m += "slice " + name + "\n";
  }
  write_text(dir / "stack.txt", m);
  return dir / "stack.txt";
}

std::vector<std::uint8_t> bytes_of(const fs::path& p) { return sinew::io::read_bytes(p); }
void put_bytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
}

}  // namespace

TEST_CASE("Slice stack: a manifest of PGM slices loads every label", "[io]") {
  const fs::path dir = scratch("good");
  const auto st = sinew::io::load_slice_stack(stack(dir, 3));
  CHECK(st.size == std::array<int, 3>{6, 5, 3});
  CHECK(st.manifest.spacing == std::array<double, 3>{0.001, 0.001, 0.005});
  CHECK(st.at(3, 2, 1) == 1);
  CHECK(st.at(0, 0, 2) == 4);
  CHECK(st.at(5, 4, 0) == 10);
  CHECK(st.manifest.labels.at(4).name == "vastus_lateralis");
}

TEST_CASE("Slice stack: a truncated PGM names the file and the offset", "[io]") {
  const fs::path dir = scratch("truncated");
  const fs::path m = stack(dir, 2);
  auto b = bytes_of(dir / "s1.pgm");
  b.resize(b.size() - 7);
  put_bytes(dir / "s1.pgm", b);
  // the header "P5\n6 5\n255\n" is 11 bytes: the pixels start at offset 11
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m),
                    Contains("s1.pgm") && Contains("truncated") && Contains("byte offset 11") && Contains("has 23"));
}

TEST_CASE("Slice stack: a corrupt PGM header names the file and the offset", "[io]") {
  const fs::path dir = scratch("corrupt");
  const fs::path m = stack(dir, 2);
  put_bytes(dir / "s0.pgm", {'P', '6', '\n', '1', ' ', '1', '\n', '2', '5', '5', '\n', 0, 0, 0});
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m),
                    Contains("s0.pgm") && Contains("not a binary PGM") && Contains("byte offset 0"));
  put_bytes(dir / "s0.pgm", {'P', '5', '\n', 'x', ' ', '1', '\n'});
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m), Contains("width is not a number") && Contains("byte offset 3"));
  put_bytes(dir / "s0.pgm", {'P', '5', ' ', '1', ' ', '1', ' ', '6', '5', '5', '3', '5', '\n', 0, 0});
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m), Contains("maxval 65535 is not 1..255"));
}

TEST_CASE("Slice stack: slices of different sizes are named", "[io]") {
  const fs::path dir = scratch("sizes");
  const fs::path m = stack(dir, 3);
  sinew::io::write_pgm(dir / "s2.pgm", slice(7, 5));
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m), Contains("s2.pgm: 7 x 5 pixels") && Contains("s0.pgm has 6 x 5"));
}

TEST_CASE("Slice stack: a label the manifest does not declare is named with its pixel and offset", "[io]") {
  const fs::path dir = scratch("label");
  const fs::path m = stack(dir, 2);
  auto im = slice(6, 5);
  im.pixels[2 * 6 + 4] = 7;  // pixel (4, 2)
  sinew::io::write_pgm(dir / "s1.pgm", im);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m), Contains("s1.pgm: pixel (4, 2) at byte offset 27") &&
                                                        Contains("label 7") && Contains("does not declare"));
}

TEST_CASE("Slice stack: a declared tissue missing from every slice is named with its line", "[io]") {
  const fs::path dir = scratch("missing");
  fs::path m = stack(dir, 2);
  std::ifstream in(m);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  // a fifth label, on line 7 of the manifest, that no slice holds
  text.insert(text.find("slice "), "label 20 muscle rectus_femoris\n");
  write_text(m, text);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m),
                    Contains("stack.txt: line 7: label 20 (muscle rectus_femoris) appears in no slice"));
}

TEST_CASE("Slice stack: a zero or negative spacing is named with its line", "[io]") {
  for (const std::string bad : {"spacing 0.001 0 0.005", "spacing -0.001 0.001 0.005", "spacing 0.001 0.001"}) {
    const fs::path dir = scratch("spacing");
    CHECK_THROWS_WITH(sinew::io::load_slice_stack(stack(dir, 1, bad)),
                      Contains("stack.txt: line 2: spacing needs three positive numbers"));
  }
}

TEST_CASE("Slice stack: the manifest's version and statements are checked", "[io]") {
  const fs::path dir = scratch("manifest");
  write_text(dir / "m.txt", "sinew-slices 2\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains("m.txt: line 1: format version 2 is not 1"));
  write_text(dir / "m.txt", "spacing 1 1 1\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains("line 1: the first statement must be"));
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 1 1 1\nlabel 3 gland\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains("line 3: tissue kind 'gland'"));
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 1 1 1\nlabel 3 fat\nslice a.pgm\nvolume v.nrrd\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains("either slice lines or one volume line"));
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "none.txt"), Contains("none.txt: cannot open"));
  // the optional origin: three finite numbers, 0 0 0 without it
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 1 1 1\norigin 0.1 -0.2\nlabel 3 fat\nslice a.pgm\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains("line 3: origin needs three finite numbers"));
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 1 1 1\norigin 0.1 -0.2 0.3\nlabel 3 fat\nslice a.pgm\n");
  CHECK(sinew::io::read_manifest(dir / "m.txt").origin == std::array<double, 3>{0.1, -0.2, 0.3});
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 1 1 1\nlabel 3 fat\nslice a.pgm\n");
  CHECK(sinew::io::read_manifest(dir / "m.txt").origin == std::array<double, 3>{0, 0, 0});
}

TEST_CASE("Slice stack: an NRRD volume loads, and a truncated one names the offset", "[io]") {
  const fs::path dir = scratch("nrrd");
  sinew::io::Volume v;
  v.size = {6, 5, 2};
  for (int z = 0; z < 2; ++z) {
    const auto s = slice(6, 5);
    v.data.insert(v.data.end(), s.pixels.begin(), s.pixels.end());
  }
  sinew::io::write_nrrd(dir / "leg.nrrd", v, {0.001, 0.001, 0.005});
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 0.001 0.001 0.005\n" + labels + "volume leg.nrrd\n");
  const auto st = sinew::io::load_slice_stack(dir / "m.txt");
  CHECK(st.size == std::array<int, 3>{6, 5, 2});
  CHECK(st.at(3, 2, 1) == 1);
  auto b = bytes_of(dir / "leg.nrrd");
  const std::size_t header = b.size() - 60;
  b.resize(b.size() - 1);
  put_bytes(dir / "leg.nrrd", b);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("leg.nrrd: truncated") &&
                                                                    Contains("byte offset " + std::to_string(header)) &&
                                                                    Contains("has 59"));
  write_text(dir / "leg.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n");
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("type 'short' is not an 8-bit"));
  write_text(dir / "leg.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 0 1\n");
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("leg.nrrd: line 4: sizes must be"));
  write_text(dir / "leg.nrrd", "PNG\n");
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("leg.nrrd: line 1: not a NRRD"));
}

#if defined(SINEW_WITH_ZLIB)
TEST_CASE("Slice stack: a gzip NRRD (3D Slicer's default) loads, and corrupt data are named", "[io]") {
  const fs::path dir = scratch("gzip");
  std::vector<std::uint8_t> raw;
  for (int z = 0; z < 2; ++z) {
    const auto s = slice(6, 5);
    raw.insert(raw.end(), s.pixels.begin(), s.pixels.end());
  }
  // gzip-wrapped deflate, as teem writes it
  std::vector<std::uint8_t> gz(256);
  z_stream z{};
  REQUIRE(deflateInit2(&z, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  z.next_in = raw.data(), z.avail_in = uInt(raw.size()), z.next_out = gz.data(), z.avail_out = uInt(gz.size());
  REQUIRE(deflate(&z, Z_FINISH) == Z_STREAM_END);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  const std::string header = "NRRD0004\ntype: unsigned char\ndimension: 3\nsizes: 6 5 2\nencoding: gzip\n\n";
  std::vector<std::uint8_t> file(header.begin(), header.end());
  file.insert(file.end(), gz.begin(), gz.end());
  put_bytes(dir / "leg.nrrd", file);
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 0.001 0.001 0.005\n" + labels + "volume leg.nrrd\n");
  const auto st = sinew::io::load_slice_stack(dir / "m.txt");
  CHECK(st.at(3, 2, 1) == 1);
  CHECK(st.at(0, 0, 0) == 4);
  file.resize(file.size() - 10);
  put_bytes(dir / "leg.nrrd", file);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"),
                    Contains("leg.nrrd: byte offset " + std::to_string(header.size())) && Contains("gzip"));
}
#endif

#if defined(SINEW_WITH_PNG)
TEST_CASE("Slice stack: PNG slices load; truncated, colour and undeclared-label PNGs are named", "[io]") {
  const fs::path dir = scratch("png");
  std::string m = "sinew-slices 1\nspacing 0.001 0.001 0.005\n" + labels;
  for (int k = 0; k < 2; ++k) {
    const std::string name = "s" + std::to_string(k) + ".png";
    sinew::io::write_png(dir / name, slice(6, 5));
    m += "slice " + name + "\n";
  }
  write_text(dir / "stack.txt", m);
  const auto st = sinew::io::load_slice_stack(dir / "stack.txt");
  CHECK(st.size == std::array<int, 3>{6, 5, 2});
  CHECK(st.at(3, 2, 1) == 1);
  CHECK(st.at(0, 0, 0) == 4);
  // an undeclared label: the pixel, without a byte offset (the data are compressed)
  auto im = slice(6, 5);
  im.pixels[2 * 6 + 4] = 7;
  sinew::io::write_png(dir / "s1.png", im);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "stack.txt"), Contains("s1.png: pixel (4, 2) has label 7"));
  // truncated
  auto b = bytes_of(dir / "s0.png");
  b.resize(b.size() / 2);
  put_bytes(dir / "s0.png", b);
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "stack.txt"), Contains("s0.png: ") && Contains("PNG"));
  // colour
  png_image rgb{};
  rgb.version = PNG_IMAGE_VERSION;
  rgb.width = 6, rgb.height = 5, rgb.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> px(6 * 5 * 3, 10);
  REQUIRE(png_image_write_to_file(&rgb, (dir / "s0.png").string().c_str(), 0, px.data(), 0, nullptr));
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "stack.txt"), Contains("s0.png: not an 8-bit grayscale PNG"));
}
#endif

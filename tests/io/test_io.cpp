// The slice-stack loader: PGM, PNG and NRRD read back what was written, and every bad input fails
// with an error that names the file and the line or byte offset.
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#if defined(SINEW_WITH_ZLIB)
#include "../support/gzip.hpp"
#endif
#if defined(SINEW_WITH_PNG)
#include <png.h>
#endif

#include <sys/stat.h>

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
  const std::vector<std::uint8_t> gz = sinew::test::gzip(raw);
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

// --- untrusted input: every path is bounded, exact, and names the file ---

TEST_CASE("read_bytes: only regular files are read, and their size is bounded", "[io]") {
  const fs::path dir = scratch("regular");
  CHECK_THROWS_WITH(sinew::io::read_bytes(dir), Contains(dir.string() + ": is a directory"));
  CHECK_THROWS_WITH(sinew::io::read_bytes("/dev/zero"), Contains("/dev/zero: is not a regular file"));
  const fs::path fifo = dir / "fifo";
  REQUIRE(mkfifo(fifo.c_str(), 0600) == 0);
  // no writer: a blocking open would wait for ever
  CHECK_THROWS_WITH(sinew::io::read_bytes(fifo), Contains("fifo: is not a regular file"));
  CHECK_THROWS_WITH(sinew::io::read_bytes(std::string("a\0b", 3)), Contains("a\\0b: the path holds a NUL byte"));
  CHECK_THROWS_WITH(sinew::io::read_bytes(dir / "none"), Contains("none: cannot open for reading"));
  write_text(dir / "ten", "0123456789");
  CHECK(sinew::io::read_bytes(dir / "ten", 10).size() == 10);
  CHECK_THROWS_WITH(sinew::io::read_bytes(dir / "ten", 9), Contains("ten: 10 bytes, more than the 9 bytes"));
  // a manifest that is a directory, or a slice that is a device, names the path
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir), Contains("is a directory"));
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 0.001 0.001 0.005\n" + labels + "slice /dev/zero\n");
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(dir / "m.txt"), Contains("/dev/zero: is not a regular file"));
}

TEST_CASE("write_bytes: a file that cannot be written is an OutputError naming it", "[io]") {
  const fs::path dir = scratch("write");
  CHECK_THROWS_AS(sinew::io::write_bytes(dir / "missing" / "f.bin", {1, 2}), sinew::OutputError);
  CHECK_THROWS_WITH(sinew::io::write_bytes(dir / "missing" / "f.bin", {1, 2}), Contains("f.bin: cannot open"));
  fs::create_directories(dir / "taken");  // a folder where the file should go: the rename fails
  CHECK_THROWS_WITH(sinew::io::write_bytes(dir / "taken", {1, 2}), Contains("taken: cannot replace"));
  CHECK_FALSE(fs::exists(dir / "taken.partial"));
}

TEST_CASE("Manifest: the grammar is strict", "[io]") {
  const fs::path dir = scratch("strict");
  const std::string head = "sinew-slices 1\nspacing 0.001 0.001 0.005\n";
  auto fails = [&](const std::string& text, const std::string& message) {
    write_text(dir / "m.txt", text);
    CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt"), Contains(message));
  };
  fails(head + "label 3 fat extra words\nslice a.pgm\n", "line 3: unexpected 'words' after the label statement");
  fails(head + "label 3 fat\nslice a.pgm b.pgm\n", "line 4: unexpected 'b.pgm' after the slice statement");
  fails("sinew-slices 1 2\n", "line 1: unexpected '2' after the sinew-slices statement");
  fails("sinew-slices 1.0\n", "line 1: format version 1.0 is not 1");
  fails(head + "sinew-slices 1\n", "line 3: a second 'sinew-slices' line");
  fails(head + "spacing 0.002 0.002 0.002\n", "line 3: a second spacing (the first is on line 2)");
  fails(head + "origin 0 0 0\norigin 0 0 1\n", "line 4: a second origin (the first is on line 3)");
  fails(head + "label 3 fat\nvolume a.nrrd\nvolume b.nrrd\n", "line 5: a second volume (the first is on line 4)");
  fails(head + "label 3 fat\nslice a.pgm\nvolume b.nrrd\n", "line 5: a volume, but line 4 names a slice");
  fails(head + "label 3 fat\nvolume b.nrrd\nslice a.pgm\n", "line 5: a slice, but line 4 names a volume");
  fails("sinew-slices 1\nspacing 0.001 0.001 0.005x\n",
        "line 2: spacing needs three positive numbers in metres (x, y, z), not '0.005x'");
  fails("sinew-slices 1\nspacing 0.001 0.001 nan\n", "not 'nan'");
  fails("sinew-slices 1\nspacing 0x1p-10 0.001 0.001\n", "not '0x1p-10'");
  fails(head + "label 3.5 fat\n", "line 3: a label is a number 0..255, not '3.5'");
  fails(head + "label 256 fat\n", "not '256'");
  fails(head + "label 3 muscle bad\"name\n", "line 3: the name 'bad\"name' is not 1 to 64 letters");
  fails(head + std::string("label 3 fat\0\n", 13), "line 3: a NUL byte");
  fails("# only a comment\n\n", "no statement (a manifest starts with 'sinew-slices 1')");
  // a spacing outside a body's voxel sizes [1e-6, 1] m is named where it is given
  fails("sinew-slices 1\nspacing 1e-300 0.001 0.001\n", "line 2: spacing 1e-300 m is outside 1e-06 to 1 m");
  fails("sinew-slices 1\nspacing 0.001 1e300 0.001\n", "line 2: spacing 1e+300 m is outside");
  fails("sinew-slices 1\nspacing 0.8 0.8 800\n", "spacing 800 m is outside");
  fails(head + "origin 0 0 1e9\n", "line 3: origin 1e+09 m is farther than 100 m");
  // the limits are options: a wider range reads what the default refuses
  write_text(dir / "m.txt", "sinew-slices 1\nspacing 2 2 2\nlabel 3 fat\nslice a.pgm\n");
  sinew::io::LoadLimits wide;
  wide.max_spacing = 10;
  CHECK(sinew::io::read_manifest(dir / "m.txt", wide).spacing == std::array<double, 3>{2, 2, 2});
  sinew::io::LoadLimits two_slices;
  two_slices.max_slices = 2;
  write_text(dir / "m.txt", head + "label 3 fat\nslice a.pgm\nslice b.pgm\nslice c.pgm\n");
  CHECK_THROWS_WITH(sinew::io::read_manifest(dir / "m.txt", two_slices),
                    Contains("line 6: more than the 2 slices a stack may have here"));
}

TEST_CASE("Slice stack: the stack's voxels are bounded before its slices are read", "[io]") {
  const fs::path dir = scratch("voxels");
  const fs::path m = stack(dir, 3);  // 3 slices of 6 x 5
  sinew::io::LoadLimits limits;
  limits.max_voxels = 89;
  CHECK_THROWS_WITH(sinew::io::load_slice_stack(m, limits),
                    Contains("stack.txt: 3 slices of 6 x 5 pixels are 90 voxels, more than the 89"));
  limits.max_voxels = 90;
  CHECK(sinew::io::load_slice_stack(m, limits).labels.size() == 90);
  limits.max_voxels = 29;
  CHECK_THROWS_WITH(sinew::io::read_pgm(dir / "s0.pgm", limits), Contains("6 x 5 pixels are more than the 29"));
}

TEST_CASE("PGM: bytes after the pixel data are refused", "[io]") {
  const fs::path dir = scratch("pgm_tail");
  sinew::io::write_pgm(dir / "a.pgm", slice(6, 5));
  auto b = bytes_of(dir / "a.pgm");
  b.push_back(0);
  put_bytes(dir / "a.pgm", b);
  CHECK_THROWS_WITH(sinew::io::read_pgm(dir / "a.pgm"),
                    Contains("a.pgm: 6 x 5 needs 30 bytes") && Contains("the file has 1 more"));
}

namespace {

/// A raw NRRD header with `sizes` and `extra` lines, then `data`.
std::vector<std::uint8_t> nrrd(const std::string& sizes, const std::string& encoding,
                               const std::vector<std::uint8_t>& data, const std::string& extra = "") {
  const std::string h =
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: " + sizes + "\nencoding: " + encoding + "\n" + extra + "\n";
  std::vector<std::uint8_t> b(h.begin(), h.end());
  b.insert(b.end(), data.begin(), data.end());
  return b;
}

}  // namespace

TEST_CASE("NRRD: sizes are checked for overflow and against the limit before anything is allocated", "[io]") {
  using sinew::io::parse_nrrd;
  // the crafted file: 65537 x 65537 x 2 would wrap a 32-bit product; it is more than 2^31 voxels
  CHECK_THROWS_WITH(parse_nrrd(nrrd("65537 65537 2", "raw", {}), "v.nrrd"),
                    Contains("v.nrrd: line 4: sizes 65537 65537 2 are more voxels than the 2147483648"));
  // a size above 2^32 is not truncated to 32 bits
  CHECK_THROWS_WITH(parse_nrrd(nrrd("4294967297 1 1", "raw", {7}), "v.nrrd"), Contains("more voxels than"));
  // three sizes whose product overflows 64 bits
  CHECK_THROWS_WITH(parse_nrrd(nrrd("4294967296 4294967296 4294967296", "raw", {}), "v.nrrd"),
                    Contains("more voxels than"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("99999999999999999999999 1 1", "raw", {}), "v.nrrd"),
                    Contains("sizes must be three positive whole numbers"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("2 -1 1", "raw", {}), "v.nrrd"), Contains("not '2 -1 1'"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("2 2 2 2", "raw", {}), "v.nrrd"), Contains("sizes must be three"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("2x 1 1", "raw", {}), "v.nrrd"), Contains("sizes must be three"));
  sinew::io::LoadLimits small;
  small.max_voxels = 7;
  CHECK_THROWS_WITH(parse_nrrd(nrrd("2 2 2", "raw", std::vector<std::uint8_t>(8)), "v.nrrd", small),
                    Contains("more voxels than the 7"));
  CHECK(parse_nrrd(nrrd("7 1 1", "raw", std::vector<std::uint8_t>(7)), "v.nrrd", small).data.size() == 7);
}

TEST_CASE("NRRD: the header is strict and the data exact", "[io]") {
  using sinew::io::parse_nrrd;
  CHECK_THROWS_WITH(parse_nrrd(nrrd("1 1 1", "raw", {0}, "sizes: 1 1 1\n"), "v.nrrd"),
                    Contains("v.nrrd: line 6: a second 'sizes' field (the first is on line 4)"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("1 1 1", "raw", {0}, "not a field\n"), "v.nrrd"), Contains("line 6: not a field"));
  CHECK_THROWS_WITH(parse_nrrd(nrrd("1 1 1", "raw", {0, 0}), "v.nrrd"),
                    Contains("1 x 1 x 1 needs 1 bytes") && Contains("the file has 1 more"));
  const std::string dim3x = "NRRD0004\ntype: uchar\ndimension: 3x\nsizes: 1 1 1\nencoding: raw\n\n";
  CHECK_THROWS_WITH(parse_nrrd(std::vector<std::uint8_t>(dim3x.begin(), dim3x.end()), "v.nrrd"),
                    Contains("line 3: dimension must be a whole number, not '3x'"));
  // key:=value pairs and fields that do not change the samples are passed over
  const auto ok = parse_nrrd(nrrd("2 1 1", "raw", {4, 5}, "space: left-posterior-superior\nsinew:=1\n"), "v.nrrd");
  CHECK(ok.data == std::vector<std::uint8_t>{4, 5});
}

#if defined(SINEW_WITH_ZLIB)
using sinew::test::gzip;

TEST_CASE("NRRD gzip: a declared size the data cannot hold is refused before it is inflated", "[io]") {
  using sinew::io::parse_nrrd;
  // the 95-byte file of the report: 1000^3 declared, a few bytes of gzip. Deflate inflates at
  // most 1032 to 1, so 40 bytes hold at most 1032 * 40 + 1024 = 42304
  const std::vector<std::uint8_t> few = gzip({1, 2, 3});
  CHECK_THROWS_WITH(parse_nrrd(nrrd("1000 1000 1000", "gzip", few), "v.nrrd"),
                    Contains("more than the " + std::to_string(few.size()) + " bytes of gzip data can inflate to"));
  // within that bound but more than the data hold: inflated in chunks, then refused as short
  CHECK_THROWS_WITH(parse_nrrd(nrrd("20 1 1", "gzip", few), "v.nrrd"),
                    Contains("corrupt or truncated gzip data: 3 of 20 bytes inflated"));
  // more data than the sizes declare
  CHECK_THROWS_WITH(parse_nrrd(nrrd("2 1 1", "gzip", few), "v.nrrd"),
                    Contains("inflate to more than the 2 bytes the sizes declare"));
  // bytes after the stream
  auto tail = few;
  tail.push_back(0);
  CHECK_THROWS_WITH(parse_nrrd(nrrd("3 1 1", "gzip", tail), "v.nrrd"), Contains("1 bytes follow the gzip stream"));
  CHECK(parse_nrrd(nrrd("3 1 1", "gzip", few), "v.nrrd").data == std::vector<std::uint8_t>{1, 2, 3});
  // a volume larger than the first chunk (1 MiB) grows its buffer as the data arrive
  std::vector<std::uint8_t> big(3u << 20);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = std::uint8_t(i * 7 % 251);
  CHECK(parse_nrrd(nrrd("1024 1024 3", "gzip", gzip(big)), "v.nrrd").data == big);
}
#endif

#if defined(SINEW_WITH_PNG)
namespace {

/// A PNG written chunk by chunk (www.w3.org/TR/png/): IHDR with `depth`, `colour` and
/// `interlace`, the `extra` chunks, IDAT of the deflated `filtered` rows (each with its filter
/// byte), IEND.
std::vector<std::uint8_t> png_bytes(std::uint32_t w, std::uint32_t h, int depth, int colour,
                                    const std::vector<std::uint8_t>& filtered,
                                    const std::vector<std::pair<std::string, std::vector<std::uint8_t>>>& extra = {},
                                    int interlace = 0) {
  std::vector<std::uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  auto be32 = [](std::vector<std::uint8_t>& b, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) b.push_back(std::uint8_t(v >> s));
  };
  auto chunk = [&](const std::string& type, const std::vector<std::uint8_t>& data) {
    be32(out, std::uint32_t(data.size()));
    std::vector<std::uint8_t> body(type.begin(), type.end());
    body.insert(body.end(), data.begin(), data.end());
    out.insert(out.end(), body.begin(), body.end());
    be32(out, std::uint32_t(crc32(0, body.data(), uInt(body.size()))));
  };
  std::vector<std::uint8_t> ihdr;
  be32(ihdr, w);
  be32(ihdr, h);
  ihdr.insert(ihdr.end(), {std::uint8_t(depth), std::uint8_t(colour), 0, 0, std::uint8_t(interlace)});
  chunk("IHDR", ihdr);
  for (const auto& [type, data] : extra) chunk(type, data);
  std::vector<std::uint8_t> z(compressBound(uLong(filtered.size())));
  uLongf n = uLongf(z.size());
  REQUIRE(compress(z.data(), &n, filtered.data(), uLong(filtered.size())) == Z_OK);
  z.resize(n);
  chunk("IDAT", z);
  chunk("IEND", {});
  return out;
}

/// Rows of 8-bit pixels with filter type 0 before each.
std::vector<std::uint8_t> rows_of(const sinew::io::Image& im) {
  std::vector<std::uint8_t> r;
  for (int y = 0; y < im.height; ++y) {
    r.push_back(0);
    for (int x = 0; x < im.width; ++x) r.push_back(im.at(x, y));
  }
  return r;
}

}  // namespace

TEST_CASE("PNG: labels are read as stored, whatever gamma chunk the file has", "[io]") {
  const auto im = slice(6, 5);
  // gAMA 1.0 (100000) against the sRGB output of libpng's simplified reader: it rescaled the
  // labels 1, 10, 20 to 21, 59, 80; the rows are read with no transform here
  const std::vector<std::uint8_t> gamma = {0, 1, 0x86, 0xa0};
  const auto b = png_bytes(6, 5, 8, 0, rows_of(im), {{"gAMA", gamma}, {"sRGB", {0}}});
  CHECK(sinew::io::parse_png(b, "g.png").image.pixels == im.pixels);
  // an interlaced file (Adam7), written by libpng, gives the same pixels
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  std::vector<std::uint8_t> adam7;
  png_set_write_fn(
      png, &adam7,
      [](png_structp p, png_bytep data, png_size_t n) {
        auto* out = static_cast<std::vector<std::uint8_t>*>(png_get_io_ptr(p));
        out->insert(out->end(), data, data + n);
      },
      nullptr);
  png_set_IHDR(png, info, 6, 5, 8, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_ADAM7, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  std::vector<png_bytep> rows;
  auto pixels = im.pixels;
  for (int y = 0; y < 5; ++y) rows.push_back(pixels.data() + 6 * y);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  CHECK(sinew::io::parse_png(adam7, "i.png").image.pixels == im.pixels);
}

TEST_CASE("PNG: bit depths other than 8 are refused, not rescaled", "[io]") {
  for (const int depth : {1, 2, 4}) {
    const std::size_t row = (6 * std::size_t(depth) + 7) / 8 + 1;
    CHECK_THROWS_WITH(sinew::io::parse_png(png_bytes(6, 5, depth, 0, std::vector<std::uint8_t>(row * 5)), "d.png"),
                      Contains("d.png: a " + std::to_string(depth) + "-bit grayscale PNG"));
  }
  CHECK_THROWS_WITH(sinew::io::parse_png(png_bytes(6, 5, 16, 0, std::vector<std::uint8_t>(13 * 5)), "d.png"),
                    Contains("a 16-bit grayscale PNG"));
  CHECK_THROWS_WITH(sinew::io::parse_png(png_bytes(6, 5, 8, 4, std::vector<std::uint8_t>(13 * 5)), "d.png"),
                    Contains("not an 8-bit grayscale PNG without alpha"));
}

TEST_CASE("PNG: a header larger than the file can hold is refused before the pixels are allocated", "[io]") {
  // like the 69-byte file of the report: 40000 x 40000 (1.6 GB, within max_voxels) with a few
  // bytes of data
  const auto b = png_bytes(40000, 40000, 8, 0, {0, 0, 0});
  CHECK_THROWS_WITH(sinew::io::parse_png(b, "h.png"),
                    Contains("h.png: 40000 x 40000 pixels, more than the " + std::to_string(b.size()) +
                             " bytes of the file can inflate to"));
  sinew::io::LoadLimits small;
  small.max_voxels = 29;
  CHECK_THROWS_WITH(sinew::io::parse_png(png_bytes(6, 5, 8, 0, rows_of(slice(6, 5))), "s.png", small),
                    Contains("6 x 5 pixels are more than the 29"));
  // too few rows in IDAT: libpng's message, named
  CHECK_THROWS_WITH(sinew::io::parse_png(png_bytes(6, 5, 8, 0, std::vector<std::uint8_t>(7, 0)), "t.png"),
                    Contains("t.png: truncated or corrupt PNG data"));
  CHECK_THROWS_WITH(sinew::io::parse_png({1, 2, 3}, "x.png"), Contains("x.png: not a PNG"));
}
#endif

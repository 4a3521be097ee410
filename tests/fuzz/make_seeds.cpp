// Writes the fuzz harnesses' seed corpora (tests/fuzz/corpus/<harness>/): small valid inputs of
// each format, and a coarse leg phantom as a whole stack. Run it to make them again:
//   build-test/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
#include <zlib.h>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <sinew/sinew.hpp>

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

void put(const fs::path& p, const Bytes& b) {
  fs::create_directories(p.parent_path());
  sinew::io::write_bytes(p, b);
}
void put(const fs::path& p, const std::string& s) { put(p, Bytes(s.begin(), s.end())); }

Bytes pgm(const sinew::io::Image& im, const std::string& header) {
  Bytes b(header.begin(), header.end());
  b.insert(b.end(), im.pixels.begin(), im.pixels.end());
  return b;
}

Bytes nrrd(const std::array<int, 3>& size, const Bytes& data, bool gzip) {
  std::ostringstream h;
  h << "NRRD0004\n# sinew seed\ntype: uchar\ndimension: 3\nsizes: " << size[0] << ' ' << size[1] << ' ' << size[2]
    << "\nspace: left-posterior-superior\nencoding: " << (gzip ? "gzip" : "raw") << "\n\n";
  const std::string s = h.str();
  Bytes b(s.begin(), s.end());
  if (!gzip) {
    b.insert(b.end(), data.begin(), data.end());
    return b;
  }
  Bytes gz(compressBound(uLong(data.size())) + 32);
  z_stream z{};
  deflateInit2(&z, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  z.next_in = const_cast<Bytef*>(data.data()), z.avail_in = uInt(data.size());
  z.next_out = gz.data(), z.avail_out = uInt(gz.size());
  deflate(&z, Z_FINISH);
  gz.resize(gz.size() - z.avail_out);
  deflateEnd(&z);
  b.insert(b.end(), gz.begin(), gz.end());
  return b;
}

/// The manifest statements of `st` before its slice or volume lines.
std::string manifest_head(const sinew::io::SliceStack& st) {
  std::ostringstream m;
  m.precision(17);
  const auto& mf = st.manifest;
  m << "sinew-slices 1\nspacing " << mf.spacing[0] << ' ' << mf.spacing[1] << ' ' << mf.spacing[2] << "\norigin "
    << mf.origin[0] << ' ' << mf.origin[1] << ' ' << mf.origin[2] << "  # top slice's corner\n";
  for (const auto& [label, info] : mf.labels) {
    m << "label " << label << ' ' << sinew::io::kind_name(info.kind);
    if (info.kind == sinew::io::TissueKind::bone || info.kind == sinew::io::TissueKind::muscle) m << ' ' << info.name;
    m << '\n';
  }
  return m.str();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds FOLDER\n");
    return 2;
  }
  const fs::path out = argv[1];
  // a 6 x 5 slice of three labels
  sinew::io::Image im{6, 5, Bytes(30, 10)};
  im.pixels[14] = 1, im.pixels[0] = 4;
  put(out / "pgm" / "plain.pgm", pgm(im, "P5\n6 5\n255\n"));
  put(out / "pgm" / "comments.pgm", pgm(im, "P5 # a comment\n6 5\n# another\n20\n"));
  put(out / "nrrd_raw" / "slices.nrrd", nrrd({6, 5, 1}, im.pixels, false));
  put(out / "nrrd_gzip" / "slices.nrrd", nrrd({6, 5, 1}, im.pixels, true));
  put(out / "nrrd_gzip" / "samples.bin", Bytes{6, 5, 1, 10, 10, 4, 1, 10});
  if (sinew::io::png_supported) {
    fs::create_directories(out / "png");
    sinew::io::write_png(out / "png" / "plain.png", im);
  }

  // a coarse phantom (29 x 29 pixels of 8 mm, 12 slices 60 mm apart): the stack and its manifests
  sinew::model::PhantomOptions po;
  po.pixel = 0.008, po.slice_spacing = 0.06;
  const sinew::io::SliceStack st = sinew::model::leg_phantom(po);
  const std::string head = manifest_head(st);
  put(out / "manifest" / "volume.txt", head + "volume leg.nrrd\n");
  std::string slices = head;
  std::string stack_pgm = "";
  const std::size_t per = std::size_t(st.size[0]) * std::size_t(st.size[1]);
  std::vector<Bytes> parts;
  for (int k = 0; k < st.size[2]; ++k) {
    slices += "slice f" + std::to_string(k + 1) + ".pgm\n";
    sinew::io::Image s{
        st.size[0], st.size[1],
        Bytes(st.labels.begin() + std::ptrdiff_t(k * per), st.labels.begin() + std::ptrdiff_t((k + 1) * per))};
    parts.push_back(pgm(s, "P5\n" + std::to_string(s.width) + " " + std::to_string(s.height) + "\n255\n"));
  }
  put(out / "manifest" / "slices.txt", slices);
  const std::string sep = "\n%%\n";
  Bytes stack(slices.begin(), slices.end());
  for (const Bytes& p : parts) {
    stack.insert(stack.end(), sep.begin(), sep.end());
    stack.insert(stack.end(), p.begin(), p.end());
  }
  put(out / "stack" / "phantom_pgm.bin", stack);
  const std::string vol = head + "volume f1.nrrd";
  Bytes volume(vol.begin(), vol.end());
  volume.insert(volume.end(), sep.begin(), sep.end());
  const Bytes nv = nrrd(st.size, st.labels, false);
  volume.insert(volume.end(), nv.begin(), nv.end());
  put(out / "stack" / "phantom_nrrd.bin", volume);
  std::printf("seeds written to %s\n", out.string().c_str());
  return 0;
}

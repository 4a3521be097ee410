// Writes the fuzz harnesses' seed corpora (tests/fuzz/corpus/<harness>/): small valid inputs of
// each format, and a coarse leg phantom as a whole stack. Run it to make them again:
//   build-test/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <sinew/sinew.hpp>

#include "../support/gzip.hpp"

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

Bytes nrrd(const std::array<int, 3>& size, const Bytes& data, bool compress) {
  std::ostringstream h;
  h << "NRRD0004\n# sinew seed\ntype: uchar\ndimension: 3\nsizes: " << size[0] << ' ' << size[1] << ' ' << size[2]
    << "\nspace: left-posterior-superior\nencoding: " << (compress ? "gzip" : "raw") << "\n\n";
  const std::string s = h.str();
  Bytes b(s.begin(), s.end());
  const Bytes body = compress ? sinew::test::gzip(data) : data;
  b.insert(b.end(), body.begin(), body.end());
  return b;
}

/// A uint8 .nii of sinew's writer as big-endian int16 labels, with a 16-byte header extension:
/// the fields the reader reads swapped, vox_offset 368.
Bytes big_endian_int16(const Bytes& nii) {
  Bytes b(nii.begin(), nii.begin() + 352);
  auto swap = [&](std::size_t at, int n) {
    std::reverse(b.begin() + std::ptrdiff_t(at), b.begin() + std::ptrdiff_t(at) + n);
  };
  swap(0, 4);
  for (std::size_t d = 0; d < 8; ++d) swap(40 + 2 * d, 2);
  b[70] = 4, b[72] = 16;  // int16, 16 bits (little-endian here, swapped below)
  swap(70, 2), swap(72, 2);
  for (std::size_t d = 0; d < 8; ++d) swap(76 + 4 * d, 4);
  const float offset = 368;
  std::memcpy(b.data() + 108, &offset, 4);
  swap(108, 4), swap(112, 4);
  b[348] = 1;  // an extension follows: 16 bytes (esize 16, ecode 0), the rest zeros
  b.resize(368, 0);
  b[355] = 16;
  for (std::size_t i = 352; i < nii.size(); ++i) b.push_back(0), b.push_back(nii[i]);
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
  // NIfTI-1: the slice as a uint8 .nii (sinew's writer), the same gzip-compressed, and as
  // big-endian int16 labels with a header extension, as other tools write them
  sinew::io::Volume slab{{6, 5, 1}, im.pixels, 0, {0, 0, 0}};
  fs::create_directories(out / "nifti");
  sinew::io::write_nifti(out / "nifti" / "slice.nii", slab, {0.001, 0.001, 0.005});
  const Bytes nii = sinew::io::read_bytes(out / "nifti" / "slice.nii", 1 << 20);
  put(out / "nifti" / "slice.nii.gz", sinew::test::gzip(nii));
  put(out / "nifti" / "int16_big_endian.nii", big_endian_int16(nii));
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
  const std::string nii_head = head + "volume f1.nii";
  Bytes nifti(nii_head.begin(), nii_head.end());
  nifti.insert(nifti.end(), sep.begin(), sep.end());
  const fs::path phantom_nii = out / "stack" / "phantom.nii";
  sinew::io::write_nifti(phantom_nii, sinew::io::Volume{st.size, st.labels, 0, {0, 0, 0}}, st.manifest.spacing);
  const Bytes nb = sinew::io::read_bytes(phantom_nii, 1 << 24);
  fs::remove(phantom_nii);
  nifti.insert(nifti.end(), nb.begin(), nb.end());
  put(out / "stack" / "phantom_nifti.bin", nifti);
  std::printf("seeds written to %s\n", out.string().c_str());
  return 0;
}

// libFuzzer harness: the whole path from a slice stack to the knee model and the bones' meshes.
// The input is a manifest and the files it names, separated by lines "%%": the manifest becomes
// manifest.txt, part i (from 1) the files fI.pgm, fI.png, fI.nrrd and fI.nii, in a folder of this
// process's own, so that the manifest can name any of them.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <sinew/sinew.hpp>

#include "harness.hpp"

namespace {

namespace fs = std::filesystem;

const fs::path& folder() {
  static const fs::path dir = [] {
    std::string name = (fs::temp_directory_path() / "sinew_fuzz_stack_XXXXXX").string();
    if (!mkdtemp(name.data())) std::abort();
    return fs::path(name);
  }();
  return dir;
}

void write(const fs::path& p, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path& dir = folder();
  for (const auto& entry : fs::directory_iterator(dir)) fs::remove_all(entry.path());
  // split at "\n%%\n"
  static const char separator[] = "\n%%\n";
  const std::size_t sep = sizeof separator - 1;
  std::size_t at = 0;
  for (int part = 0; at <= size && part < 64; ++part) {
    const std::uint8_t* end =
        size - at >= sep ? static_cast<const std::uint8_t*>(memmem(data + at, size - at, separator, sep)) : nullptr;
    const std::size_t n = end ? std::size_t(end - (data + at)) : size - at;
    if (part == 0) {
      write(dir / "manifest.txt", data + at, n);
    } else {
      for (const char* ext : {".pgm", ".png", ".nrrd", ".nii"})
        write(dir / ("f" + std::to_string(part) + ext), data + at, n);
    }
    at += n + sep;
  }
  // small limits keep each run quick; the loaders' bounds are the same code at any limit
  sinew::io::LoadLimits limits;
  limits.max_voxels = std::uint64_t(1) << 22;
  limits.max_slices = 256;
  sinew::fuzz::guarded([&] {
    const sinew::io::SliceStack st = sinew::io::load_slice_stack(dir / "manifest.txt", limits);
    sinew::model::SliceModelOptions<double> o;
    o.fat.ring_spacing = 0.06;
    const auto model = sinew::model::knee_model_from_slices<double>(st, {}, o);
    sinew::model::bone_meshes_from_slices<double>(st, model.skeleton, o);
  });
  return 0;
}

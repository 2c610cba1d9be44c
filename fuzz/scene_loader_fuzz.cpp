// libFuzzer target: strata's scene loader on one JSON scene and the mesh files it may name.
//
// An input is a JSON scene, optionally followed by files for it, each after a marker line:
//   {"objects": [{"mesh": "mesh.obj"}]}
//   #--file mesh.obj
//   v 0 0 0 ...
//   #--file mesh.mtl
//   newmtl ...
// The files are written to a private directory (the scene's base directory) before parsing, so
// the mesh importer reads them as it reads users' files. Names are restricted to [a-z0-9._] and
// at most 8 files, so an input cannot write outside that directory.
//
// The contract under test: parse_scene either returns a Scene whose arrays agree with each other
// or throws strata::Error with a one-line message naming the origin; anything else (another
// exception, a crash, a sanitizer report, a leak, an allocation over libFuzzer's -malloc_limit_mb)
// is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

#include "strata/error.hpp"
#include "strata/scene.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path& work_dir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("strata-fuzz-" + std::to_string(getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

bool safe_name(std::string_view n) {
  if (n.empty() || n.size() > 32 || n[0] == '.') return false;
  for (char c : n)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '_')) return false;
  return true;
}

[[noreturn]] void contract_broken(const std::string& what) {
  std::printf("scene_loader_fuzz: %s\n", what.c_str());  // stdout: scripts/fuzz closes stderr (warnings)
  std::fflush(stdout);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  static constexpr std::string_view kMarker = "\n#--file ";
  const fs::path& dir = work_dir();
  for (const auto& e : fs::directory_iterator(dir)) fs::remove_all(e.path());

  std::size_t end = input.find(kMarker);
  const std::string scene(input.substr(0, end));
  for (int files = 0; end != std::string_view::npos && files < 8; ++files) {
    std::size_t name_at = end + kMarker.size();
    std::size_t line_end = input.find('\n', name_at);
    if (line_end == std::string_view::npos) break;
    std::string_view name = input.substr(name_at, line_end - name_at);
    end = input.find(kMarker, line_end);
    std::string_view body = input.substr(line_end + 1, end == std::string_view::npos ? std::string_view::npos : end - line_end - 1);
    if (!safe_name(name)) continue;
    std::ofstream(dir / std::string(name), std::ios::binary).write(body.data(), std::streamsize(body.size()));
  }

  try {
    const strata::Scene s = strata::parse_scene(scene, "fuzz.json", dir.string());
    const std::size_t t = s.triangle_count();
    if (s.positions.size() != 3 * t || s.normals.size() != 3 * t) contract_broken("positions/normals do not match the triangles");
    for (uint32_t m : s.triangle_material)
      if (m >= s.materials.size()) contract_broken("a triangle's material index is out of range");
    for (const strata::Object& o : s.objects)
      if (uint64_t(o.first_triangle) + o.triangle_count > t) contract_broken("an object's triangles are out of range");
    for (const strata::Mirror& m : s.mirrors)
      if (m.object >= s.objects.size()) contract_broken("a mirror's object is out of range");
    if (s.width < 1 || s.height < 1) contract_broken("an empty image was accepted");
  } catch (const strata::Error& e) {
    const std::string msg = e.what();
    if (msg.rfind("fuzz.json", 0) != 0) contract_broken("an error that does not name the scene: " + msg);
    if (msg.find('\n') != std::string::npos) contract_broken("an error of more than one line: " + msg);
  }
  return 0;
}

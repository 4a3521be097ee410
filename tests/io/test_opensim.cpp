// OpenSim Storage files: the documented header, the labels' line, the rows read back; bad
// tables are refused by name.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/io/opensim.hpp>

namespace {
std::vector<std::string> lines(const std::filesystem::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}
}  // namespace

TEST_CASE("write_storage: OpenSim's header, the labels by name, a row a time", "[io]") {
  sinew::io::StorageTable t;
  t.name = "knee_flexion";
  t.labels = {"knee", "biceps_femoris_long_force"};
  t.add(0.0, {0.0, 12.5});
  t.add(0.1, {30.25, 400.0});
  const auto path = std::filesystem::temp_directory_path() / "sinew_test_storage.mot";
  sinew::io::write_storage(path, t);
  const auto l = lines(path);
  REQUIRE(l.size() == 9);
  CHECK(l[0] == "knee_flexion");
  CHECK(l[1] == "version=1");
  CHECK(l[2] == "nRows=2");
  CHECK(l[3] == "nColumns=3");
  CHECK(l[4] == "inDegrees=yes");
  CHECK(l[5] == "endheader");
  CHECK(l[6] == "time\tknee\tbiceps_femoris_long_force");
  std::istringstream row(l[8]);
  double time = 0, knee = 0, force = 0;
  row >> time >> knee >> force;
  CHECK(time == 0.1);
  CHECK(knee == 30.25);
  CHECK(force == 400.0);
  std::filesystem::remove(path);
}

TEST_CASE("write_storage: bad labels and rows are named", "[io][input]") {
  sinew::io::StorageTable t;
  t.labels = {"knee"};
  CHECK_THROWS_WITH(t.add(0.0, {1.0, 2.0}), Catch::Contains("2 values for 1 columns"));
  CHECK_THROWS_WITH(t.add(0.0, {NAN}), Catch::Contains("column 'knee'") && Catch::Contains("not finite"));
  t.add(0.5, {1.0});
  CHECK_THROWS_WITH(t.add(0.5, {1.0}), Catch::Contains("not after the last"));
  const auto path = std::filesystem::temp_directory_path() / "sinew_test_storage_bad.mot";
  for (const char* bad : {"two words", "", "time"}) {
    sinew::io::StorageTable b;
    b.labels = {bad};
    CHECK_THROWS_WITH(sinew::io::write_storage(path, b), Catch::Contains("must be a word without whitespace"));
  }
  sinew::io::StorageTable twice;
  twice.labels = {"knee", "knee"};
  CHECK_THROWS_WITH(sinew::io::write_storage(path, twice), Catch::Contains("'knee' appears twice"));
  CHECK_THROWS_AS(sinew::io::write_storage("/nonexistent-folder/x.mot", t), sinew::OutputError);
}

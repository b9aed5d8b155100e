// Parameters: RABBIT's values, validation messages that name the field, the JSON round trip and
// the errors of load().
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "test_util.hpp"

namespace bipedpbc {
namespace {

namespace fs = std::filesystem;

// Runs f and expects a bipedpbc::Error whose message contains `needle`.
template <class F>
void expect_error(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no Error thrown; expected one mentioning '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << needle << "'";
  }
}

TEST(Parameters, RabbitValues) {
  const Parameters p = Parameters::rabbit();
  EXPECT_DOUBLE_EQ(p.total_mass(), 32.0);
  EXPECT_DOUBLE_EQ(p.torso.length, 0.625);
  EXPECT_DOUBLE_EQ(p.femur.com, 0.11);
  EXPECT_DOUBLE_EQ(p.tibia.inertia, 0.20);
  EXPECT_DOUBLE_EQ(p.gravity, 9.81);
  EXPECT_EQ(p.rotor_inertia, 0.0);  // rotors off by default
  EXPECT_NO_THROW(p.validate());
  EXPECT_DOUBLE_EQ(Model().parameters().total_mass(), 32.0);
}

TEST(Parameters, ValidateNamesTheBadField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<std::function<void(Parameters&)>, std::string>> cases = {
      {[](Parameters& p) { p.torso.mass = 0; }, "torso.mass"},
      {[](Parameters& p) { p.femur.mass = -1; }, "femur.mass"},
      {[](Parameters& p) { p.tibia.length = 0; }, "tibia.length"},
      {[](Parameters& p) { p.torso.length = -0.6; }, "torso.length"},
      {[](Parameters& p) { p.femur.com = 0.41; }, "femur.com"},  // beyond the 0.4 m femur
      {[](Parameters& p) { p.tibia.com = -0.01; }, "tibia.com"},
      {[](Parameters& p) { p.torso.inertia = -0.1; }, "torso.inertia"},
      {[nan](Parameters& p) { p.femur.length = nan; }, "femur.length"},
      {[nan](Parameters& p) { p.tibia.inertia = nan; }, "tibia.inertia"},
      {[nan](Parameters& p) { p.gravity = nan; }, "gravity"},
      {[](Parameters& p) { p.gear_ratio = 0; }, "gear_ratio"},
  };
  for (const auto& [mutate, field] : cases) {
    Parameters p = Parameters::rabbit();
    mutate(p);
    expect_error([&] { p.validate(); }, field);
    expect_error([&] { Model m(p); }, field);  // the model refuses them too
  }
}

void expect_same(const Parameters& a, const Parameters& b) {
  for (const auto& [x, y] : {std::pair{a.torso, b.torso}, {a.femur, b.femur}, {a.tibia, b.tibia}}) {
    EXPECT_EQ(x.mass, y.mass);
    EXPECT_EQ(x.length, y.length);
    EXPECT_EQ(x.com, y.com);
    EXPECT_EQ(x.inertia, y.inertia);
  }
  EXPECT_EQ(a.gravity, b.gravity);
  EXPECT_EQ(a.rotor_inertia, b.rotor_inertia);
  EXPECT_EQ(a.gear_ratio, b.gear_ratio);
}

// Values that are not short decimals, so the round trip must keep all 17 digits.
Parameters odd_parameters() {
  Parameters p;
  p.torso = {12.0 / 7, 0.625 + 1e-13, 0.1 / 3, 1.33};
  p.femur.inertia = std::sqrt(0.2);
  p.tibia.mass = 3.2e-3;
  p.gravity = 1.62;
  p.rotor_inertia = 0.000332;
  p.gear_ratio = 47.5;
  return p;
}

TEST(Parameters, JsonRoundTripIsExact) {
  const Parameters p = odd_parameters();
  expect_same(Parameters::from_json(p.to_json()), p);
  expect_same(Parameters::from_json(Parameters::rabbit().to_json()), Parameters::rabbit());
}

// Each test writes into its own directory (ctest may run tests in parallel).
class ParameterFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("bipedpbc_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) +
            "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const fs::path path = dir_ / name;
    std::ofstream(path) << text;
    return path.string();
  }
  fs::path dir_;
};

// A valid file with one replacement applied to its text.
std::string edited(const std::string& from, const std::string& to) {
  std::string text = Parameters::rabbit().to_json();
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return text.replace(pos, from.size(), to);
}

TEST_F(ParameterFiles, SaveLoadRoundTrip) {
  const Parameters p = odd_parameters();
  const std::string path = (dir_ / "p.json").string();
  p.save(path);
  expect_same(Parameters::load(path), p);
}

TEST_F(ParameterFiles, LoadErrorsSayWhatIsWrong) {
  const std::string missing = (dir_ / "no_such_file.json").string();
  expect_error([&] { Parameters::load(missing); }, missing);
  expect_error([&] { Parameters::load(write("bad.json", "{\"format\": ")); }, "not valid JSON");
  expect_error([&] { Parameters::load(write("array.json", "[1, 2]")); }, "JSON object");
  expect_error([&] { Parameters::load(write("key.json", edited("\"gravity\"", "\"gravty\""))); },
               "gravty");
  expect_error([&] { Parameters::load(write("link.json", edited("\"com\"", "\"centre\""))); },
               "centre");
  expect_error([&] { Parameters::load(write("format.json", edited("bipedpbc-parameters", "other"))); },
               "format");
  expect_error([&] { Parameters::load(write("version.json", edited("\"version\": 1", "\"version\": 2"))); },
               "version");
  expect_error([&] { Parameters::load(write("type.json", edited("9.81", "\"9.81\""))); }, "gravity");
  expect_error([&] { Parameters::load(write("value.json", edited("\"mass\": 12.0", "\"mass\": -12.0"))); },
               "torso.mass");
  // The file name is part of every message about a file's content.
  expect_error([&] { Parameters::load(write("named.json", "{}")); }, "named.json");
}

}  // namespace
}  // namespace bipedpbc

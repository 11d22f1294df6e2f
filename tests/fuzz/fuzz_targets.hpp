// The bodies of the libFuzzer targets (tests/fuzz/<name>.cpp), one per parser or decoder. Each
// takes one input, feeds it to the code under test and returns 0. Documented rejections (the
// parser's own error type) are caught inside; anything else escaping (a crash, a sanitizer
// report, another exception, an abort) is a finding. The same bodies run in two places: under
// libFuzzer (libfuzzer_main.cpp, FORESIGHT_FUZZ=ON, clang) and in the normal build, where
// fuzz_corpus_test replays every committed corpus and regression input through them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace foresight::fuzz {

using FuzzBody = int (*)(const std::uint8_t* data, std::size_t size);

int FuzzScene(const std::uint8_t* data, std::size_t size);            // sim_hil::ParseScenario
int FuzzDrivesYaml(const std::uint8_t* data, std::size_t size);       // drivers::ParseDeviceConfig
int FuzzPushParamsYaml(const std::uint8_t* data, std::size_t size);   // models::ParsePushParams
int FuzzRobotYaml(const std::uint8_t* data, std::size_t size);        // rt::ParseRobotConfig
int FuzzSimYaml(const std::uint8_t* data, std::size_t size);          // bench::ParseHilConfig
int FuzzCanopenMaster(const std::uint8_t* data, std::size_t size);    // CANopen master, CiA 402, codecs
int FuzzCannelloni(const std::uint8_t* data, std::size_t size);       // drivers::DecodeCannelloni
int FuzzMcapReader(const std::uint8_t* data, std::size_t size);       // rt::ReadMcap, ReadRunLog, record codec
int FuzzPerceptionFrame(const std::uint8_t* data, std::size_t size);  // perception::PerceptionPipeline

struct FuzzTarget {
  std::string_view name;  // the executable, and the folder under corpus/, regressions/ and dict/
  FuzzBody body;
};

// Every target, in the order scripts/fuzz runs them.
inline constexpr std::array<FuzzTarget, 9> kFuzzTargets = {{
    {"fuzz_scene", FuzzScene},
    {"fuzz_drives_yaml", FuzzDrivesYaml},
    {"fuzz_push_params_yaml", FuzzPushParamsYaml},
    {"fuzz_robot_yaml", FuzzRobotYaml},
    {"fuzz_sim_yaml", FuzzSimYaml},
    {"fuzz_canopen_master", FuzzCanopenMaster},
    {"fuzz_cannelloni", FuzzCannelloni},
    {"fuzz_mcap_reader", FuzzMcapReader},
    {"fuzz_perception_frame", FuzzPerceptionFrame},
}};

}  // namespace foresight::fuzz

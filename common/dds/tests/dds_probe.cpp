// retarget_dds_probe: a tiny DDS process for the cross-process tests of retarget_dds.
//
//   publish:   retarget_dds_probe --domain-id N --publish request,schedule,command,status,telemetry
//                  --vehicles sc-a,sc-b --count K [--rate-hz R] [--wait-readers M] [--linger-s S]
//              writes samples 1..K per vehicle to each topic (telemetry at R Hz; K = 0: until
//              stopped), prints "published <total>", then stays up (durable history lives in the
//              writer) until SIGTERM/SIGINT or --linger-s. --segments S: S segments per schedule.
//   subscribe: retarget_dds_probe --domain-id N --subscribe status --expect K [--timeout-s S]
//              prints "received <vehicle> <id>" per sample and "done <n>"; exit 0 iff n >= K.
//
// Sample content is a deterministic function of (topic, vehicle, id) so that the test can
// check every field it cares about on the other side (ProbeSchedule() is shared with it).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include "probe_samples.hpp"
#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/reader.hpp"
#include "retarget/dds/writer.hpp"

// Inside namespace retarget: Fast DDS declares a global `namespace dds`, so an unqualified
// `dds::` at global scope would be ambiguous.
namespace retarget {
namespace {

using namespace std::chrono_literals;

void Say(const std::string& line) {
  std::cout << line << std::endl;  // flushed: the test polls the file
}

template <class T, class Make>
void PublishAll(dds::Writer<T>& writer, const std::vector<std::string>& vehicles, int count, Make make, int& total) {
  for (int id = 1; id <= count; ++id) {
    for (const std::string& vehicle : vehicles) {
      if (!writer.Write(make(vehicle, id))) throw std::runtime_error("write refused on " + writer.topic_name());
      ++total;
    }
  }
}

template <class T>
int Subscribe(dds::Participant& participant, int expect, double timeout_s, const std::vector<std::string>& vehicles) {
  typename dds::Reader<T>::Options options;
  options.vehicle_ids = vehicles;
  dds::Reader<T> reader(participant, options);
  Say("ready");
  int received = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (received < expect && std::chrono::steady_clock::now() < deadline && !dds::ShutdownRequested()) {
    if (auto sample = reader.WaitFor(20ms)) {
      ++received;
      Say("received " + std::string(sample->vehicle_id()) + " " + std::to_string(probe::IdOf(*sample)));
    }
  }
  Say("done " + std::to_string(received));
  return received >= expect ? 0 : 1;
}

}  // namespace

int RunProbe(int argc, char** argv) {
  dds::InstallShutdownHandlers();
  CLI::App app{"retarget_dds_probe: publish or subscribe test samples over DDS"};
  int domain_id = 0;
  std::string profiles_file;
  std::vector<std::string> publish_topics;
  std::string subscribe_topic;
  std::vector<std::string> vehicles{"sc-a"};
  int count = 1;
  double rate_hz = 50.0;
  int wait_readers = 0;
  double linger_s = 60.0;
  int expect = 1;
  double timeout_s = 20.0;
  int segments = 10;
  app.add_option("--domain-id", domain_id, "DDS domain id")->required()->check(CLI::Range(0, dds::kMaxDomainId));
  app.add_option("--profiles", profiles_file, "Fast DDS profiles file (default: the source config)");
  auto* publish = app.add_option("--publish", publish_topics, "topics to publish: request,schedule,command,status,telemetry")
                      ->delimiter(',')
                      ->check(CLI::IsMember({"request", "schedule", "command", "status", "telemetry"}));
  auto* subscribe = app.add_option("--subscribe", subscribe_topic, "topic to subscribe to")
                        ->check(CLI::IsMember({"request", "schedule", "command", "status", "telemetry"}));
  publish->excludes(subscribe);
  app.add_option("--vehicles", vehicles, "vehicle ids")->delimiter(',');
  app.add_option("--count", count, "samples per vehicle and topic (telemetry: 0 = until stopped)")->check(CLI::NonNegativeNumber);
  app.add_option("--rate-hz", rate_hz, "telemetry rate")->check(CLI::PositiveNumber);
  app.add_option("--wait-readers", wait_readers, "wait for this many readers per topic before publishing");
  app.add_option("--linger-s", linger_s, "stay up this long after publishing")->check(CLI::NonNegativeNumber);
  app.add_option("--segments", segments, "segments per published schedule")->check(CLI::PositiveNumber);
  app.add_option("--expect", expect, "subscribe: samples to receive");
  app.add_option("--timeout-s", timeout_s, "subscribe: give up after this long")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  if (publish_topics.empty() && subscribe_topic.empty()) {
    std::cerr << "retarget_dds_probe: give --publish or --subscribe\n";
    return 2;
  }

  try {
    dds::ParticipantOptions options;
    options.domain_id = domain_id;
    options.profiles_file = profiles_file;
    options.name = "retarget_dds_probe";
    dds::Participant participant(options);

    if (!subscribe_topic.empty()) {
      if (subscribe_topic == "request") return Subscribe<msg::RetargetRequest>(participant, expect, timeout_s, {});
      if (subscribe_topic == "schedule") return Subscribe<msg::TorqueSchedule>(participant, expect, timeout_s, {});
      if (subscribe_topic == "command") return Subscribe<msg::TorqueCommand>(participant, expect, timeout_s, {});
      if (subscribe_topic == "telemetry") return Subscribe<msg::Telemetry>(participant, expect, timeout_s, {});
      return Subscribe<msg::RetargetStatus>(participant, expect, timeout_s, {});
    }

    auto has = [&](const char* name) {
      for (const auto& topic : publish_topics) {
        if (topic == name) return true;
      }
      return false;
    };
    std::optional<dds::Writer<msg::RetargetRequest>> requests;
    std::optional<dds::Writer<msg::TorqueSchedule>> schedules;
    std::optional<dds::Writer<msg::TorqueCommand>> commands;
    std::optional<dds::Writer<msg::RetargetStatus>> statuses;
    std::optional<dds::Writer<msg::Telemetry>> telemetry;
    if (has("request")) requests.emplace(participant);
    if (has("schedule")) schedules.emplace(participant);
    if (has("command")) commands.emplace(participant);
    if (has("status")) statuses.emplace(participant);
    if (has("telemetry")) telemetry.emplace(participant);
    Say("ready");
    if (wait_readers > 0) {
      auto wait = [&](auto& writer) {
        if (writer && !writer->WaitForReaders(wait_readers, 30s)) {
          throw std::runtime_error("no reader matched on " + writer->topic_name() + " within 30 s");
        }
      };
      wait(requests), wait(schedules), wait(commands), wait(statuses), wait(telemetry);
    }

    int total = 0;
    if (requests) PublishAll(*requests, vehicles, count, probe::ProbeRequest, total);
    if (schedules) {
      PublishAll(*schedules, vehicles, count,
                 [segments](const std::string& vehicle, int id) { return probe::ProbeSchedule(vehicle, id, segments); },
                 total);
    }
    if (commands) PublishAll(*commands, vehicles, count, probe::ProbeCommand, total);
    if (statuses) PublishAll(*statuses, vehicles, count, probe::ProbeStatus, total);
    if (telemetry) {
      const auto period = std::chrono::duration<double>(1.0 / rate_hz);
      auto next = std::chrono::steady_clock::now();
      for (int id = 1; (count == 0 || id <= count) && !dds::ShutdownRequested(); ++id) {
        for (const std::string& vehicle : vehicles) {
          telemetry->Write(probe::ProbeTelemetry(vehicle, id));
          ++total;
        }
        if (id == 1) Say("streaming");
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        std::this_thread::sleep_until(next);
      }
    }
    Say("published " + std::to_string(total));
    dds::WaitForShutdownFor(std::chrono::duration<double>(linger_s));
    Say("bye");
    return 0;
  } catch (const std::exception& error) {
    std::cerr << "retarget_dds_probe: " << error.what() << "\n";
    return 1;
  }
}

}  // namespace retarget

int main(int argc, char** argv) { return retarget::RunProbe(argc, argv); }

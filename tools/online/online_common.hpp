// Helpers shared by the online subcommands: DDS options, message formatting.
#pragma once

#include "retarget/dds/participant.hpp"
#include "retarget/dds/process.hpp"
#include "retarget/dds/topics.hpp"

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace retarget::tools {

/// --domain-id, --config, --discovery-server, --security and --identity, shared by every subcommand
/// that talks DDS.
struct BusOptions {
  int domain_id = 0;
  std::string config_dir;
  /// DDS Security folder (`retarget security init`); empty: no security.
  std::string security_dir;
  /// True when --security was given (even empty: an error, never an insecure participant).
  bool secure = false;
  /// The identity of the security folder the CLI authenticates as (default "operator").
  std::string identity = "operator";
  /// Fast DDS Discovery Server list (`--discovery-server HOST:PORT[,HOST:PORT]`); empty: multicast.
  std::string discovery_servers;
  /// Adds the options to `command`. The domain defaults to $RETARGET_DOMAIN_ID or 0.
  void AddTo(CLI::App* command);
  /// Creates the participant; throws dds::DdsError with a message naming the problem.
  std::unique_ptr<dds::Participant> Connect(const std::string& name) const;
};

/// Checks a --vehicle value as the fleet loader does (config::VehicleIdProblem: 1..64
/// printable characters, the IDL's bound): a bad one is a usage error (exit 2) naming the
/// problem, before anything is sent (a 300-character id used to abort in fastcdr).
CLI::Validator VehicleIdValidator();

/// Checks a --psi-deg value: finite, |Psi| <= core::kMaxTargetAngleMagnitudeRad.
CLI::Validator TargetAngleDegValidator();

/// "received", "rejected", ... (dds::ToString of msg::RetargetState, as a C string).
const char* StateName(msg::RetargetState state);

/// One line each, for `echo` and progress output.
std::string Describe(const msg::Telemetry& t);
std::string Describe(const msg::RetargetStatus& s);
std::string Describe(const msg::TorqueSchedule& s);

/// A number for JSON: JSON has no infinity or NaN, so those are written as the strings
/// "inf", "-inf" and "nan".
nlohmann::json JsonNumber(double v);

/// JSON lines for `echo --json`.
/// The vehicle identified in flight: {"I": [..4], "T": [..2], "relative_std", "windows"}, or
/// null when none was.
nlohmann::json ToJsonValue(const msg::VehicleParameters& v);
/// "I = (..), T = (..), relative std <= .., N windows", or "none".
std::string Describe(const msg::VehicleParameters& v);
std::string ToJson(const msg::Telemetry& t);
std::string ToJson(const msg::RetargetStatus& s);
std::string ToJson(const msg::TorqueSchedule& s);

}  // namespace retarget::tools

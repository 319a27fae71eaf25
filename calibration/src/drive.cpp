#include "sail/calibration/drive.hpp"

#include <array>
#include <optional>
#include <stdexcept>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/vehicle_model/car_can.hpp"

namespace sail::cal {

namespace {

constexpr std::uint32_t kSpeedId = 0xB4;         // SPEED (180)
constexpr std::uint32_t kPcmCruiseId = 0x1D2;    // PCM_CRUISE (466)
constexpr std::uint32_t kBrakeModuleId = 0x226;  // BRAKE_MODULE (550)
constexpr std::uint32_t kAccControlId = 0x343;   // ACC_CONTROL (835)
constexpr double kKmhToMps = 1.0 / 3.6;

struct Plan {
  std::shared_ptr<const can::Codec> codec = vm::project_codec();
  const can::CompiledMessage *speed, *pcm, *brake, *acc;
  int speed_v, active, gas_released, brake_pressed, accel_cmd;
  // Which of them carry the Toyota checksum in their last byte (a CHECKSUM signal).
  bool speed_sum, pcm_sum, brake_sum, acc_sum;

  static const can::CompiledMessage* must(const can::Codec& c, std::uint32_t id) {
    const auto* m = c.find(id, false);
    if (!m) throw std::logic_error("project DBC has no message " + std::to_string(id));
    return m;
  }
  static int must(const can::CompiledMessage* m, std::string_view signal) {
    const int i = m->index_of(signal);
    if (i < 0) throw std::logic_error("project DBC has no signal " + std::string(signal));
    return i;
  }
  Plan() {
    speed = must(*codec, kSpeedId);
    pcm = must(*codec, kPcmCruiseId);
    brake = must(*codec, kBrakeModuleId);
    acc = must(*codec, kAccControlId);
    speed_v = must(speed, "SPEED");
    active = must(pcm, "CRUISE_ACTIVE");
    gas_released = must(pcm, "GAS_RELEASED");
    brake_pressed = must(brake, "BRAKE_PRESSED");
    accel_cmd = must(acc, "ACCEL_CMD");
    speed_sum = speed->index_of("CHECKSUM") >= 0;
    pcm_sum = pcm->index_of("CHECKSUM") >= 0;
    brake_sum = brake->index_of("CHECKSUM") >= 0;
    acc_sum = acc->index_of("CHECKSUM") >= 0;
  }
};

const Plan& plan() {
  static const Plan p;
  return p;
}

}  // namespace

Drive extract_drive(const std::vector<can::Frame>& frames, const DriveOptions& options) {
  const Plan& p = plan();
  Drive drive;
  if (frames.empty()) return drive;
  const std::int64_t t0_ns = frames.front().t_ns;
  std::array<double, 256> values_buf{};
  double* values = values_buf.data();

  bool active = false, gas_released = false, brake_pressed = false;
  std::optional<double> last_cmd;  // the car holds the last valid ACCEL_CMD
  std::optional<DriveSegment> open;
  double last_t = 0;

  auto close = [&](double t_end) {
    if (!open) return;
    DriveSegment seg = std::move(*open);
    open.reset();
    seg.end_s = t_end;
    if (seg.end_s - seg.start_s < options.min_segment_s) return;
    std::erase_if(seg.speeds, [&](const SpeedPoint& s) { return s.t_s < seg.start_s || s.t_s > seg.end_s; });
    if (seg.speeds.size() < 2) return;
    drive.stats.engaged_s += seg.end_s - seg.start_s;
    drive.segments.push_back(std::move(seg));
  };

  for (std::size_t i = 0; i < frames.size(); ++i) {
    const can::Frame& f = frames[i];
    if (f.t_ns < frames[i == 0 ? 0 : i - 1].t_ns)
      throw std::invalid_argument("frame " + std::to_string(i) + " goes back in time");
    ++drive.stats.frames;
    if (f.extended || f.error || f.rtr) continue;
    const can::CompiledMessage* m = nullptr;
    if (f.id == kSpeedId) m = p.speed;
    else if (f.id == kPcmCruiseId) m = p.pcm;
    else if (f.id == kBrakeModuleId) m = p.brake;
    else if (f.id == kAccControlId) m = p.acc;
    if (!m || m->plans.size() > values_buf.size()) continue;
    const bool has_checksum = m == p.speed ? p.speed_sum : m == p.pcm ? p.pcm_sum : m == p.brake ? p.brake_sum : p.acc_sum;
    if (has_checksum && (f.len == 0 || f.data[f.len - 1] != can::toyota_checksum(f))) {
      ++drive.stats.bad_checksum;
      continue;
    }
    if (p.codec->decode(*m, f, values) != can::DecodeStatus::ok) continue;
    const double t = static_cast<double>(f.t_ns - t0_ns) * 1e-9;
    last_t = t;

    if (m == p.speed) {
      ++drive.stats.speed_frames;
      if (open) open->speeds.push_back({t, values[p.speed_v] * kKmhToMps});
      continue;
    }
    if (m == p.acc) {
      ++drive.stats.acc_frames;
      last_cmd = values[p.accel_cmd];
      if (open) open->commands.push_back({t, *last_cmd});
      continue;
    }
    if (m == p.pcm) {
      active = values[p.active] != 0;
      gas_released = values[p.gas_released] != 0;
    } else {
      brake_pressed = values[p.brake_pressed] != 0;
    }
    const bool engaged = active && gas_released && !brake_pressed;
    if (engaged && !open) {
      DriveSegment seg;
      seg.engaged_s = t;
      seg.start_s = t + options.trim_start_s;
      seg.commands.push_back({t, last_cmd.value_or(0.0)});
      open = std::move(seg);
    } else if (!engaged && open) {
      close(t);
    }
  }
  close(last_t);
  return drive;
}

Drive read_drive(const std::string& path, const DriveOptions& options) {
  auto reader = can::open_log_reader(path);
  std::vector<can::Frame> frames;
  while (auto f = reader->next()) frames.push_back(*f);
  Drive d;
  try {
    d = extract_drive(frames, options);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (d.stats.speed_frames == 0) throw std::runtime_error(path + ": no SPEED (0xB4) frame with a good checksum");
  if (d.stats.acc_frames == 0) throw std::runtime_error(path + ": no ACC_CONTROL (0x343) frame with a good checksum");
  return d;
}

}  // namespace sail::cal

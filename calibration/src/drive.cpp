#include "sail/calibration/drive.hpp"

#include <array>
#include <optional>
#include <stdexcept>

#include "sail/can/log_bad_lines.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/vehicle_model/car_can.hpp"

namespace sail::calibration {

namespace {

constexpr std::uint32_t kSpeedId = 0xB4;         // SPEED (180)
constexpr std::uint32_t kPcmCruiseId = 0x1D2;    // PCM_CRUISE (466)
constexpr std::uint32_t kBrakeModuleId = 0x226;  // BRAKE_MODULE (550)
constexpr std::uint32_t kAccControlId = 0x343;   // ACC_CONTROL (835)
constexpr double kMpsPerKmh = 1.0 / 3.6;

struct Plan {
  std::shared_ptr<const can::Codec> codec = vehicle_model::project_codec();
  const can::CompiledMessage *speed, *pcm, *brake, *acc;
  int speed_v, active, gas_released, brake_pressed, accel_cmd, release, accel_net, acc_braking;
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
    release = must(acc, "RELEASE_STANDSTILL");
    accel_net = must(pcm, "ACCEL_NET");
    acc_braking = must(pcm, "ACC_BRAKING");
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

DriveBuilder::DriveBuilder(DriveOptions options) : options_(options) {}

void DriveBuilder::close(double t_end) {
  if (!open_) return;
  DriveSegment seg = std::move(*open_);
  open_.reset();
  seg.end_s = t_end;
  if (seg.end_s - seg.start_s < options_.min_segment_s) return;
  std::erase_if(seg.speeds, [&](const SpeedPoint& s) { return s.t_s < seg.start_s || s.t_s > seg.end_s; });
  if (seg.speeds.size() < 2) return;
  drive_.stats.engaged_s += seg.end_s - seg.start_s;
  drive_.segments.push_back(std::move(seg));
}

void DriveBuilder::add(const can::Frame& f) {
  const Plan& p = plan();
  if (drive_.stats.frames == 0) t0_ns_ = f.t_ns;
  else if (f.t_ns < last_ns_)
    throw std::invalid_argument("frame " + std::to_string(drive_.stats.frames) + " goes back in time");
  last_ns_ = f.t_ns;
  ++drive_.stats.frames;
  if (f.extended || f.error || f.rtr) return;
  const can::CompiledMessage* m = nullptr;
  bool has_checksum = false;
  if (f.id == kSpeedId) m = p.speed, has_checksum = p.speed_sum;
  else if (f.id == kPcmCruiseId) m = p.pcm, has_checksum = p.pcm_sum;
  else if (f.id == kBrakeModuleId) m = p.brake, has_checksum = p.brake_sum;
  else if (f.id == kAccControlId) m = p.acc, has_checksum = p.acc_sum;
  if (!m || m->plans.size() > values_.size()) return;
  if (has_checksum && (f.len == 0 || f.data[f.len - 1] != can::toyota_checksum(f))) {
    ++drive_.stats.bad_checksum;
    return;
  }
  double* values = values_.data();
  if (p.codec->decode(*m, f, values) != can::DecodeStatus::ok) {
    ++drive_.stats.bad_length;
    return;
  }
  const double t = static_cast<double>(f.t_ns - t0_ns_) * 1e-9;
  last_t_ = t;

  if (m == p.speed) {
    ++drive_.stats.speed_frames;
    if (open_) open_->speeds.push_back({t, values[p.speed_v] * kMpsPerKmh});
    return;
  }
  if (m == p.acc) {
    ++drive_.stats.acc_frames;
    last_cmd_ = values[p.accel_cmd];
    last_release_ = values[p.release] != 0;
    if (open_) open_->commands.push_back({t, *last_cmd_, last_release_});
    return;
  }
  if (m == p.pcm) {
    active_ = values[p.active] != 0;
    gas_released_ = values[p.gas_released] != 0;
    if (open_) open_->pcm.push_back({t, values[p.accel_net], values[p.acc_braking] != 0});
  } else {
    brake_pressed_ = values[p.brake_pressed] != 0;
  }
  const bool engaged = active_ && gas_released_ && !brake_pressed_;
  if (engaged && !open_) {
    DriveSegment seg;
    seg.engaged_s = t;
    seg.start_s = t + options_.trim_start_s;
    seg.commands.push_back({t, last_cmd_.value_or(0.0), last_release_});
    open_ = std::move(seg);
  } else if (!engaged && open_) {
    close(t);
  }
}

Drive DriveBuilder::finish() {
  close(last_t_);
  Drive out = std::move(drive_);
  drive_ = Drive{};
  return out;
}

Drive extract_drive(const std::vector<can::Frame>& frames, const DriveOptions& options) {
  DriveBuilder b(options);
  for (const can::Frame& f : frames) b.add(f);
  return b.finish();
}

Drive read_drive(const std::string& path, const DriveOptions& options, const std::function<void(const std::string&)>& warn) {
  can::BadLines bad;
  auto reader = can::open_log_reader(path, can::naming_bad_lines(bad, warn));
  DriveBuilder b(options);  // streamed: a long log is never held whole
  try {
    while (auto f = reader->next()) b.add(*f);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (bad.count > 0) throw std::runtime_error(can::bad_lines_text(path, bad));
  Drive d = b.finish();
  if (d.stats.speed_frames == 0) throw std::runtime_error(path + ": no SPEED (0xB4) frame with a good checksum");
  if (d.stats.acc_frames == 0) throw std::runtime_error(path + ": no ACC_CONTROL (0x343) frame with a good checksum");
  return d;
}

}  // namespace sail::calibration

#include "sail/bench/replay.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "sail/can/log_bad_lines.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/firmware/firmware.hpp"
#include "sail/firmware/nmea.hpp"
#include "sail/firmware/vsl_record.hpp"
#include "sail/firmware/vsl_snapshot.hpp"
#include "sail/text/file.hpp"

namespace sail::bench {

namespace {

constexpr std::uint32_t kAccControlId = 0x343;

bool firmware_output(const can::Frame& f) {
  return !f.extended && (f.id == kAccControlId || f.id == firmware::kTelemetryStateId || f.id == firmware::kTelemetrySpeedId ||
                         f.id == firmware::kTelemetryAccelId);
}

struct TimedLine {
  std::int64_t t_ns;
  std::string text;
  std::size_t line = 0;  // in the file, from 1
};

// The whole of `text` as a number of at most `digits` digits, or -1.
std::int64_t digits_of(std::string_view text, std::size_t digits) {
  std::int64_t v = -1;
  if (text.empty() || text.size() > digits || text.find_first_not_of("0123456789") != std::string_view::npos) return -1;
  std::from_chars(text.data(), text.data() + text.size(), v);
  return v;
}

// "(1637062200.100000) $GPRMC,..." -> (time, sentence); whole microseconds, exactly.
std::vector<TimedLine> read_gps(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<TimedLine> out;
  std::string line;
  std::size_t n = 0;
  for (sail::text::LineRead got; (got = sail::text::read_line_capped(in, line)) != sail::text::LineRead::end;) {
    ++n;
    if (got == sail::text::LineRead::too_long)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": line longer than " +
                               sail::text::byte_size_text(sail::text::kMaxLineBytes));
    if (line.empty()) continue;
    const std::size_t close = line.find(") ");
    const std::size_t dot = line.find('.');
    if (line[0] != '(' || close == std::string::npos || dot == std::string::npos || dot > close || close - dot != 7)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) +
                               ": expected \"(seconds.microseconds) sentence\"");
    // Seconds since 1970 that fit in int64 nanoseconds (until 2262), as a stamp must.
    const std::int64_t sec = digits_of(std::string_view(line).substr(1, dot - 1), 10);
    const std::int64_t usec = digits_of(std::string_view(line).substr(dot + 1, 6), 6);
    if (sec < 0 || sec > 9'000'000'000LL || usec < 0)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": bad time stamp");
    out.push_back({sec * 1'000'000'000LL + usec * 1000LL, line.substr(close + 2), n});
  }
  return out;
}

struct VslLine {
  firmware::VslRecord record;
  std::size_t line = 0;  // in the file, from 1
};

std::vector<VslLine> read_vsl(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<VslLine> out;
  std::string line;
  std::size_t n = 0;
  for (sail::text::LineRead got; (got = sail::text::read_line_capped(in, line)) != sail::text::LineRead::end;) {
    ++n;
    if (got == sail::text::LineRead::too_long)
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": line longer than " +
                               sail::text::byte_size_text(sail::text::kMaxLineBytes));
    if (line.empty()) continue;
    try {
      out.push_back({firmware::parse_vsl_record_line(line), n});
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(path.string() + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return out;
}

}  // namespace

ReplayResult replay_firmware(const ReplayOptions& o) {
  // The recorded bus: the car's frames are inputs, the firmware's ACC_CONTROL the reference.
  std::vector<can::Frame> inputs, recorded, recorded_tel, replayed_tel;
  ReplayResult result;
  {
    can::BadLines bad;
    auto reader = can::open_log_reader(o.bus_log.string(), can::naming_bad_lines(bad, o.warn));
    while (auto f = reader->next()) {
      if (firmware_output(*f)) {
        if (f->id == kAccControlId) recorded.push_back(*f);
        else recorded_tel.push_back(*f);
      } else {
        inputs.push_back(*f);
      }
    }
    result.bad_lines = bad.count;
  }
  const std::vector<TimedLine> sentences = o.gps ? read_gps(*o.gps) : std::vector<TimedLine>{};
  const std::vector<VslLine> responses = o.vsl ? read_vsl(*o.vsl) : std::vector<VslLine>{};
  if (recorded.empty() && !o.start_ns) throw std::runtime_error(o.bus_log.string() + ": no ACC_CONTROL frames to replay against");

  result.recorded_frames = recorded.size();
  result.inputs_frames = inputs.size();
  result.inputs_sentences = sentences.size();
  result.inputs_vsl = responses.size();

  firmware::Firmware firmware(o.firmware_config_text.empty() ? firmware::FirmwareConfig{}
                                                       : firmware::FirmwareConfig::from_text(o.firmware_config_text));
  const std::int64_t start = o.start_ns.value_or(recorded.front().t_ns);
  std::int64_t end = start;
  if (!inputs.empty()) end = std::max(end, inputs.back().t_ns);
  if (!recorded.empty()) end = std::max(end, recorded.back().t_ns + 999);  // the log keeps microseconds

  // What the firmware skips of the recorded inputs, named by file and line (it only counts).
  auto warn = [&](const std::filesystem::path& file, std::size_t line, const std::string& why) {
    if (o.warn) o.warn(file.string() + ":" + std::to_string(line) + ": " + why);
  };
  std::size_t i_frame = 0, i_gps = 0, i_vsl = 0;
  auto deliver_upto = [&](std::int64_t t) {
    for (;;) {
      const std::int64_t tf = i_frame < inputs.size() ? inputs[i_frame].t_ns : INT64_MAX;
      const std::int64_t tg = i_gps < sentences.size() ? sentences[i_gps].t_ns : INT64_MAX;
      const std::int64_t tv = i_vsl < responses.size() ? responses[i_vsl].record.t_ns : INT64_MAX;
      const std::int64_t first = std::min({tf, tg, tv});
      if (first > t || first == INT64_MAX) return;
      if (tf == first) {
        firmware.on_frame(inputs[i_frame], tf);
        ++i_frame;
      } else if (tg == first) {
        const TimedLine& g = sentences[i_gps];
        const firmware::NmeaResult parsed = firmware::parse_nmea(g.text);
        if (parsed.status == firmware::NmeaStatus::bad_checksum || parsed.status == firmware::NmeaStatus::malformed)
          warn(*o.gps, g.line, "NMEA sentence skipped (" + std::string(firmware::to_string(parsed.status)) + "): " + parsed.error);
        firmware.on_nmea(g.text, tg);
        ++i_gps;
      } else {
        const VslLine& v = responses[i_vsl];
        const firmware::Counters before = firmware.counters();
        firmware.on_vsl_response(v.record.response, tv);
        const firmware::Counters& after = firmware.counters();
        if (after.vsl_parse_errors > before.vsl_parse_errors || after.vsl_rejected_rows > before.vsl_rejected_rows) {
          const firmware::VslParseResult parsed =
              firmware::parse_vsl_snapshot(v.record.response.body, firmware.config().vsl_limits);
          if (!parsed.snapshot) warn(*o.vsl, v.line, "VSL body rejected: " + parsed.error);
          else
            for (const auto& row : parsed.snapshot->rejected) warn(*o.vsl, v.line, "VSL row rejected: " + row.reason);
        }
        ++i_vsl;
      }
    }
  };

  std::vector<can::Frame> replayed;
  firmware::FirmwareOutputs out;
  std::unique_ptr<can::LogWriter> writer;
  if (o.out) writer = can::open_log_writer(o.out->string(), can::LogFormat::candump);
  const can::BusName bus = inputs.empty() ? can::BusName("can0") : inputs.front().bus;
  // Inputs before the first step (the plant's first frames share its instant) go first.
  for (std::int64_t d = start; d <= end; d = firmware.next_deadline_ns()) {
    deliver_upto(d);
    firmware.step(d, out);
    for (auto f : out.frames) {
      f.bus = bus;
      if (writer) writer->write(f);
      if (f.id == kAccControlId && !f.extended) replayed.push_back(f);
      else replayed_tel.push_back(f);
    }
  }
  result.replayed_frames = replayed.size();
  if (writer) writer->close();
  for (const auto& [name, value] : firmware.counters().items()) result.firmware_counters.emplace_back(name, value);
  // The firmware's telemetry frames say which state diverged first (gantry, VSL, mode).
  for (std::size_t k = 0; k < std::min(recorded_tel.size(), replayed_tel.size()); ++k) {
    const can::Frame& r = recorded_tel[k];
    const can::Frame& p = replayed_tel[k];
    if (r.id != p.id || r.len != p.len || !std::equal(r.data.begin(), r.data.begin() + r.len, p.data.begin())) {
      result.first_telemetry_divergence = TelemetryDivergence{k, static_cast<double>(r.t_ns - start) * 1e-9, r.id};
      break;
    }
  }

  // The diff: per signal max error over the common frames, and the first divergence.
  const can::Codec& codec = firmware::project_codec();
  const can::CompiledMessage* acc = codec.find("ACC_CONTROL");
  if (!acc) throw std::logic_error("the project DBC has no ACC_CONTROL");
  if (!(o.time_tolerance_s >= 0) || !std::isfinite(o.time_tolerance_s))
    throw std::invalid_argument("time tolerance must be a finite number of seconds >= 0");
  if (!(o.value_tolerance >= 0) || !std::isfinite(o.value_tolerance))
    throw std::invalid_argument("value tolerance must be a finite number >= 0");
  // The integrity signals as the monitor of can/integrity.hpp finds them.
  const bool has_checksum = !can::checksum_scheme_for(*acc->message, can::MessageMonitor::Options{}.default_checksum).empty();
  const std::string counter_name = can::MessageMonitor::Options{}.counter_signal;
  for (std::size_t k = 0; k < acc->size(); ++k) {
    const std::string& name = acc->signal(k).name;
    result.signals.push_back({name, 0.0, (has_checksum && name == "CHECKSUM") || name == counter_name, 0});
  }
  // Times at the log's microsecond; the tolerance in whole microseconds.
  const std::int64_t time_tol_us = std::llround(o.time_tolerance_s * 1e6);
  std::vector<double> a(acc->size()), b(acc->size());
  const std::size_t common = std::min(recorded.size(), replayed.size());
  for (std::size_t k = 0; k < common; ++k) {
    const can::Frame& r = recorded[k];
    const can::Frame& p = replayed[k];
    codec.decode(*acc, r, a.data());
    codec.decode(*acc, p, b.data());
    bool same = true, within = true;
    for (std::size_t s = 0; s < a.size(); ++s) {
      const double err = std::fabs(a[s] - b[s]);
      SignalError& se = result.signals[s];
      se.max_abs_error = std::max(se.max_abs_error, err);
      if (a[s] != b[s]) same = false;
      if (!(err <= o.value_tolerance)) {
        ++se.frames_differing;
        if (se.integrity) continue;
        within = false;
        if (!result.first_divergence)
          result.first_divergence = Divergence{k, static_cast<double>(r.t_ns - start) * 1e-9, se.signal, a[s], b[s]};
      }
    }
    const std::int64_t dt_us = std::llabs(r.t_ns / 1000 - p.t_ns / 1000);
    result.max_time_error_s = std::max(result.max_time_error_s, static_cast<double>(dt_us) * 1e-6);
    const bool time_within = dt_us <= time_tol_us;
    if (!time_within && !result.first_divergence)
      result.first_divergence = Divergence{k, static_cast<double>(r.t_ns - start) * 1e-9, "<timing>",
                                           static_cast<double>(r.t_ns - start) * 1e-9,
                                           static_cast<double>(p.t_ns - start) * 1e-9};
    if (within && time_within) ++result.matching_frames;
    if (same && dt_us == 0 && std::equal(r.data.begin(), r.data.begin() + r.len, p.data.begin()) && r.len == p.len)
      ++result.identical_frames;
  }
  if (recorded.size() != replayed.size() && !result.first_divergence) {
    result.first_divergence = Divergence{common,
                                         common < recorded.size() ? static_cast<double>(recorded[common].t_ns - start) * 1e-9
                                                                  : static_cast<double>(replayed[common].t_ns - start) * 1e-9,
                                         "<count>", static_cast<double>(recorded.size()),
                                         static_cast<double>(replayed.size())};
  }
  return result;
}

}  // namespace sail::bench

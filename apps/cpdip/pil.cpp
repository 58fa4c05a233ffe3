#include "pil.hpp"

#include <dlfcn.h>
#include <fmt/format.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "cpdip/codegen/float_bound.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip_fw/framing.h"
#include "cpdip_fw/pil.h"
#include "tools.hpp"

namespace cpdip::cli {

// the firmware's files, embedded (apps/cpdip/CMakeLists.txt)
std::string_view PilSource(std::string_view name);

namespace {

namespace fs = std::filesystem;

struct Board {
  std::string_view name, machine, cpu, summary;
  std::vector<std::string> flags;  // arm-none-eabi-gcc's
};

const std::vector<Board>& Boards() {
  static const std::vector<Board> boards = {
      {"mps2-an386",
       "mps2-an386",
       "cortex-m4",
       "Cortex-M4F, single-precision FPU",
       {"-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16"}},
      {"mps2-an500",
       "mps2-an500",
       "cortex-m7",
       "Cortex-M7, double-precision FPU",
       {"-mcpu=cortex-m7", "-mfpu=fpv5-d16"}},
  };
  return boards;
}

const Board& FindBoard(const std::string& name) {
  for (const Board& b : Boards()) {
    if (b.name == name) return b;
  }
  throw InputError(fmt::format(
      "pil: --board {}: expected mps2-an386 (Cortex-M4F) or mps2-an500 (Cortex-M7), the MPS2 "
      "boards whose UART the image drives",
      name));
}

// a program on PATH (the variable `env`, when set, names it instead)
fs::path Need(const char* env, const char* program, const char* package) {
  const char* set = std::getenv(env);
  const std::string name = set != nullptr && *set != '\0' ? set : program;
  if (std::optional<fs::path> p = FindProgram(name)) return *p;
  throw InputError(fmt::format(
      "pil: {} is needed and was not found{} (Debian: apt-get install {})", name,
      set != nullptr && *set != '\0' ? fmt::format(" (from {})", env) : std::string(" on PATH"),
      package));
}

void WriteText(const fs::path& p, std::string_view text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(fmt::format("pil: could not write {}", p.string()));
}

// the embedded firmware files and where they go in the work folder
struct Embedded {
  std::string_view asset, path;
};
constexpr Embedded kFiles[] = {
    {"error_h", "include/cpdip_fw/error.h"},
    {"framing_h", "include/cpdip_fw/framing.h"},
    {"pil_h", "include/cpdip_fw/pil.h"},
    {"protocol_h", "include/cpdip_fw/protocol.h"},
    {"hal_h", "include/cpdip_fw/hal.h"},
    {"plant_h", "include/cpdip_fw/plant.h"},
    {"bytes_h", "src/bytes.h"},
    {"protocol_c", "src/protocol.c"},
    {"framing_c", "src/framing.c"},
    {"pil_c", "src/pil.c"},
    {"uart_h", "port/uart.h"},
    {"uart_c", "port/uart.c"},
    {"startup_c", "port/startup.c"},
    {"pil_main_c", "port/pil_main.c"},
    {"systick_h", "port/systick.h"},
    {"mps2_ld", "port/mps2.ld"},
    {"pil_shim_c", "host/pil_shim.c"},
};

std::string Tail(const std::string& text, std::size_t lines = 20) {
  std::size_t at = text.size();
  for (std::size_t n = 0; n <= lines && at > 0; ++n) {
    at = text.rfind('\n', at - 1);
    if (at == std::string::npos) return text;
  }
  return text.substr(at + 1);
}

// The host build of the generated code: the shim's three functions
// (firmware/ports/host/pil_shim.c) in a shared library
class HostController {
 public:
  explicit HostController(const fs::path& library) {
    handle_ = dlopen(library.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_ == nullptr) {
      throw InputError(
          fmt::format("pil: could not load the host build {}: {}", library.string(), dlerror()));
    }
    reset_ = reinterpret_cast<Reset>(dlsym(handle_, "cpdip_pil_host_reset"));
    arm_ = reinterpret_cast<Arm>(dlsym(handle_, "cpdip_pil_host_arm"));
    step_ = reinterpret_cast<StepFn>(dlsym(handle_, "cpdip_pil_host_step"));
    if (reset_ == nullptr || arm_ == nullptr || step_ == nullptr) {
      throw InputError(
          fmt::format("pil: the host build {} lacks the shim's functions", library.string()));
    }
  }
  ~HostController() { dlclose(handle_); }
  HostController(const HostController&) = delete;
  HostController& operator=(const HostController&) = delete;

  struct Out {
    double u = 0, u_controller = 0;
    State estimate = State::Zero();
    int saturated = 0, mode = 0, trip = 0;
  };
  void ResetAndArm(const std::int32_t counts[3]) {
    reset_(counts);
    arm_();
  }
  Out Step(const std::int32_t counts[3], bool healthy) {
    double real[8];
    int ints[3];
    step_(counts, healthy ? 1 : 0, real, ints);
    Out o;
    o.u = real[0];
    o.u_controller = real[1];
    for (int i = 0; i < 6; ++i) o.estimate[i] = real[2 + i];
    o.saturated = ints[0];
    o.mode = ints[1];
    o.trip = ints[2];
    return o;
  }

 private:
  using Reset = void (*)(const std::int32_t*);
  using Arm = void (*)();
  using StepFn = void (*)(const std::int32_t*, int, double*, int*);
  void* handle_ = nullptr;
  Reset reset_ = nullptr;
  Arm arm_ = nullptr;
  StepFn step_ = nullptr;
};

// The target's UART: the PIL messages COBS-framed on the emulator's socket
class TargetLink {
 public:
  TargetLink(int fd, Process& emulator, fs::path log)
      : fd_(fd), emulator_(emulator), log_(std::move(log)) {
    cpdip_fw_deframer_reset(&deframer_);
  }
  ~TargetLink() { close(fd_); }
  TargetLink(const TargetLink&) = delete;
  TargetLink& operator=(const TargetLink&) = delete;

  void Send(const cpdip_fw_pil_message& m) {
    std::uint8_t datagram[CPDIP_FW_PIL_MAX_SIZE];
    std::uint8_t frame[CPDIP_FW_FRAME_MAX];
    const long n = cpdip_fw_pil_encode(&m, datagram, sizeof datagram);
    const long f =
        n > 0 ? cpdip_fw_frame_encode(datagram, static_cast<std::size_t>(n), frame, sizeof frame)
              : n;
    if (f <= 0) throw std::logic_error("pil: a message that does not encode");
    std::size_t sent = 0;
    while (sent < static_cast<std::size_t>(f)) {
      const ssize_t w = ::send(fd_, frame + sent, static_cast<std::size_t>(f) - sent, MSG_NOSIGNAL);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) Gone("the target's UART closed while sending to it");
      sent += static_cast<std::size_t>(w);
    }
  }

  // the next whole message of `type` (others are a protocol error)
  cpdip_fw_pil_message Receive(std::uint8_t type, const std::string& waiting_for) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    for (;;) {
      while (at_ < n_) {
        std::size_t len = 0;
        if (cpdip_fw_deframer_push(&deframer_, in_[at_++], &len) == 1) {
          cpdip_fw_pil_message m;
          if (cpdip_fw_pil_decode(deframer_.buf, len, &m) != CPDIP_FW_OK) {
            ++damaged_;
            continue;
          }
          if (m.type != type) {
            Gone(fmt::format("the target sent message type {} while {} was awaited", m.type,
                             waiting_for));
          }
          return m;
        }
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          until - std::chrono::steady_clock::now());
      if (left.count() <= 0) Gone(fmt::format("no answer in 20 s to {}", waiting_for));
      pollfd p{fd_, POLLIN, 0};
      const int r = poll(&p, 1, static_cast<int>(std::min<long>(left.count(), 200)));
      if (r < 0 && errno != EINTR) Gone("poll failed on the target's UART");
      if (r <= 0) {
        if (emulator_.Poll()) Gone(fmt::format("the emulator ended while {}", waiting_for));
        continue;
      }
      const ssize_t got = recv(fd_, in_, sizeof in_, 0);
      if (got <= 0) Gone(fmt::format("the target's UART closed while {}", waiting_for));
      n_ = static_cast<std::size_t>(got);
      at_ = 0;
    }
  }
  long damaged() const { return damaged_; }

 private:
  [[noreturn]] void Gone(const std::string& why) {
    emulator_.Wait(1.0);
    throw InputError(fmt::format("pil: {}; the emulator's output ({}):\n{}", why, log_.string(),
                                 Tail(Slurp(log_))));
  }
  int fd_;
  Process& emulator_;
  fs::path log_;
  cpdip_fw_deframer deframer_{};
  std::uint8_t in_[4096];
  std::size_t n_ = 0, at_ = 0;
  long damaged_ = 0;
};

std::array<std::int32_t, 3> CountsOf(const ControllerParams& c, const Eigen::Vector3d& positions) {
  std::array<std::int32_t, 3> n{};
  for (int i = 0; i < 3; ++i) {
    n[i] = static_cast<std::int32_t>(std::llround(positions[i] / c.resolution[i]) -
                                     std::llround(c.zero_counts[i]));
  }
  return n;
}

std::string_view TripName(int code) {
  for (const TripReasonInfo& t : kTripReasons) {
    if (t.c_code == code) return t.name;
  }
  return "?";
}

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

}  // namespace

PilResult RunPil(const PilRequest& request) {
  const auto started = std::chrono::steady_clock::now();
  const Board& board = FindBoard(request.board);
  const SimulationConfig& cfg = request.scenario.config;
  if (cfg.ideal) {
    throw InputError(fmt::format(
        "pil: scenario {}: ideal (exact full-state feedback) reads no encoders, and the generated "
        "controller runs on counts: leave ideal out",
        request.scenario.name));
  }
  if (!(request.duration_s > 0.0) || !std::isfinite(request.duration_s)) {
    throw InputError(
        fmt::format("pil: --duration {} s: expected a finite time > 0", request.duration_s));
  }
  const fs::path gcc =
      Need("CPDIP_ARM_GCC", "arm-none-eabi-gcc", "gcc-arm-none-eabi libnewlib-arm-none-eabi");
  const fs::path qemu = Need("CPDIP_QEMU_ARM", "qemu-system-arm", "qemu-system-arm");
  const fs::path cc = Need("CPDIP_HOST_CC", "cc", "gcc");
  const bool is_double = request.precision == codegen::Precision::kDouble;

  // the code, the image and the host's library, in a folder of their own
  TempDir work("pil");
  const fs::path dir = work.path();
  for (const Embedded& e : kFiles) WriteText(dir / e.path, PilSource(e.asset));
  const codegen::GeneratedController g =
      codegen::GenerateController(request.spec, request.precision, "cpdip_ctl");
  WriteText(dir / "gen" / g.header_name, g.header);
  WriteText(dir / "gen" / g.source_name, g.source);
  const fs::path image = dir / "pil.elf", build_log = dir / "build.log";
  std::vector<std::string> arm = {gcc.string()};
  arm.insert(arm.end(), board.flags.begin(), board.flags.end());
  for (const char* a : {"-mthumb", "-mfloat-abi=hard", "-std=c99", "-O2", "-ffunction-sections",
                        "-fdata-sections"}) {
    arm.emplace_back(a);
  }
  arm.insert(arm.end(), request.target_cflags.begin(), request.target_cflags.end());
  for (const char* inc : {"include", "src", "port", "gen"})
    arm.push_back("-I" + (dir / inc).string());
  for (const char* src : {"src/protocol.c", "src/framing.c", "src/pil.c", "port/uart.c",
                          "port/startup.c", "port/pil_main.c", "gen/cpdip_ctl.c"}) {
    arm.push_back((dir / src).string());
  }
  for (const std::string& a :
       {std::string("-T"), (dir / "port/mps2.ld").string(), std::string("-nostartfiles"),
        std::string("--specs=rdimon.specs"), std::string("-Wl,--gc-sections"), std::string("-lm"),
        std::string("-o"), image.string()}) {
    arm.push_back(a);
  }
  if (RunTool(arm, build_log, "gcc-arm-none-eabi libnewlib-arm-none-eabi") != 0) {
    throw ToolError(fmt::format("pil: arm-none-eabi-gcc could not build the image:\n{}",
                                Tail(Slurp(build_log))));
  }
  const fs::path library = dir / "host.so";
  if (RunTool({cc.string(), "-std=c99", "-O2", "-fPIC", "-shared", "-I" + (dir / "gen").string(),
               (dir / "host/pil_shim.c").string(), (dir / "gen/cpdip_ctl.c").string(), "-o",
               library.string()},
              build_log, "gcc") != 0) {
    throw ToolError(fmt::format("pil: {} could not build the host's library:\n{}", cc.string(),
                                Tail(Slurp(build_log))));
  }
  HostController host(library);

  // the emulator, its UART0 on a socket this end listens on
  const fs::path socket_path = dir / "uart0.sock";
  const int listener = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (listener < 0 || socket_path.string().size() >= sizeof addr.sun_path) {
    throw InputError(fmt::format("pil: cannot make the socket {}", socket_path.string()));
  }
  std::strncpy(addr.sun_path, socket_path.c_str(), sizeof addr.sun_path - 1);
  if (bind(listener, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      listen(listener, 1) != 0) {
    close(listener);
    throw InputError(
        fmt::format("pil: cannot listen on {}: {}", socket_path.string(), std::strerror(errno)));
  }
  const fs::path emulator_log = dir / "qemu.log";
  // -icount shift=5: 32 ns of the emulated clock an instruction, so that
  // SysTick (25 MHz) counts 0.8 ticks an instruction on every run
  Process emulator(
      {qemu.string(), "-M", std::string(board.machine), "-cpu", std::string(board.cpu),
       "-nographic", "-monitor", "none", "-chardev", "socket,id=uart0,path=" + socket_path.string(),
       "-serial", "chardev:uart0", "-semihosting-config", "enable=on,target=native", "-icount",
       "shift=5", "-kernel", image.string()},
      emulator_log);
  int conn = -1;
  for (int waited = 0; conn < 0; waited += 100) {
    pollfd p{listener, POLLIN, 0};
    if (poll(&p, 1, 100) > 0) conn = accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (conn < 0 && (emulator.Poll() || waited > 20000)) {
      close(listener);
      emulator.Wait(1.0);
      throw InputError(fmt::format(
          "pil: qemu-system-arm -M {} did not open the target's UART (does this qemu have the "
          "board?):\n{}",
          board.machine, Tail(Slurp(emulator_log))));
    }
  }
  close(listener);
  TargetLink target(conn, emulator, emulator_log);
  const cpdip_fw_pil_message hello = target.Receive(CPDIP_FW_PIL_HELLO, "the target's hello");
  if (hello.real_bytes != (is_double ? 8u : 4u) || hello.calibration_ticks == 0u) {
    throw InputError(fmt::format(
        "pil: the target's hello: a controller of {}-byte reals, calibration {} ticks: expected "
        "{} and > 0",
        hello.real_bytes, hello.calibration_ticks, is_double ? 8 : 4));
  }

  // the loop: the rig simulated here, the target's command applied
  PilResult res;
  res.board = board.name;
  res.cpu = fmt::format("{} (CPUID 0x{:08x})", board.summary, hello.cpuid);
  res.precision = is_double ? "double" : "float";
  res.state_bytes = hello.state_bytes;
  res.stack_painted = hello.stack_bytes;
  const rt::RunnerConfig run = docs::RunnerConfigFor(cfg);
  const ControllerParams& cp = run.controller;
  Controller cpp(cp);
  Supervisor supervisor(run.limits);
  supervisor.Arm();
  SimulatedPlant plant(EffectivePlantParams(cfg), cfg.x0);
  const double ts = cp.period_s;
  const long n = std::lround(request.duration_s / ts);
  const long plan_n = cp.tracking ? static_cast<long>(cp.tracking->samples()) : 0;
  res.swingup = cp.tracking != nullptr;
  Recorder recorder(true, static_cast<std::size_t>(n) + 1, cp.x_ref);
  std::vector<ControllerOutput> cpp_out;
  std::vector<double> target_uc, cpp_u, target_u;
  std::vector<bool> either_tripped;  // by period: the target's or the C++'s supervisor
  cpp_out.reserve(static_cast<std::size_t>(n));
  double instructions_sum = 0.0;
  int last_trip = 0;
  const auto mismatch = [&](long k, const char* against, const char* what, double t, double w,
                            double bound) {
    if (!res.first_mismatch) res.first_mismatch = PilMismatch{k, against, what, t, w, bound};
  };
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * ts;
    const State x = plant.state();
    if (std::optional<std::string> why = FallVerdict(cfg, x, plant.left_domain(), k < plan_n)) {
      res.fell = true;
      res.fell_reason = *why;
      break;
    }
    const Measurement m = plant.Read();
    const std::array<std::int32_t, 3> counts = CountsOf(cp, m.positions);
    cpdip_fw_pil_message step{};
    step.type = CPDIP_FW_PIL_STEP;
    step.period = static_cast<std::uint32_t>(k);
    step.flags =
        static_cast<std::uint8_t>((m.healthy ? CPDIP_FW_PIL_FLAG_HEALTHY : 0u) |
                                  (k == 0 ? CPDIP_FW_PIL_FLAG_RESET | CPDIP_FW_PIL_FLAG_ARM : 0u));
    for (int i = 0; i < 3; ++i) step.counts[i] = counts[i];
    target.Send(step);
    const cpdip_fw_pil_message r =
        target.Receive(CPDIP_FW_PIL_RESULT, fmt::format("awaiting period {}'s result", k));
    if (r.period != static_cast<std::uint32_t>(k)) {
      throw InputError(fmt::format("pil: period {}: the target answered period {}", k, r.period));
    }
    ++res.periods;
    // the host build, on the same counts
    if (k == 0) host.ResetAndArm(counts.data());
    const HostController::Out h = host.Step(counts.data(), m.healthy);
    const bool host_same = SameBits(r.u_v, h.u) && SameBits(r.u_controller_v, h.u_controller) &&
                           r.mode == h.mode && r.trip == h.trip &&
                           (r.saturated != 0) == (h.saturated != 0);
    if (host_same) {
      ++res.equal_host;
    } else if (!SameBits(r.u_v, h.u)) {
      mismatch(k, "host", "u_v", r.u_v, h.u, 0.0);
    } else if (!SameBits(r.u_controller_v, h.u_controller)) {
      mismatch(k, "host", "u_controller_v", r.u_controller_v, h.u_controller, 0.0);
    } else {
      mismatch(k, "host",
               r.mode != h.mode   ? "mode"
               : r.trip != h.trip ? "trip"
                                  : "saturated",
               r.mode != h.mode   ? r.mode
               : r.trip != h.trip ? r.trip
                                  : r.saturated,
               r.mode != h.mode   ? h.mode
               : r.trip != h.trip ? h.trip
                                  : h.saturated,
               0.0);
    }
    // the C++ controller and supervisor, on the same counts
    Measurement mc;
    mc.t_s = m.t_s;
    mc.positions << counts[0], counts[1], counts[2];
    mc.in_counts = true;
    mc.healthy = m.healthy;
    if (k == 0) cpp.Reset(mc);
    const ControllerOutput out = cpp.Step(mc);
    const double u_cpp = supervisor.Update(mc, out, m.t_s);
    cpp.Applied(u_cpp);
    cpp_out.push_back(out);
    cpp_u.push_back(u_cpp);
    target_u.push_back(r.u_v);
    target_uc.push_back(r.u_controller_v);
    either_tripped.push_back(r.trip != 0 || supervisor.tripped());
    // the target's command drives the rig
    plant.Write(r.u_v);
    recorder.Add(t, x, r.u_v, m.positions, h.estimate, r.saturated != 0 && r.trip == 0);
    plant.Advance(ts);
    instructions_sum +=
        static_cast<double>(r.ticks) * hello.calibration_instructions / hello.calibration_ticks;
    res.instructions_max = std::max(
        res.instructions_max,
        static_cast<double>(r.ticks) * hello.calibration_instructions / hello.calibration_ticks);
    last_trip = r.trip;
    if (res.swingup && k + 1 >= plan_n && r.trip == 0) res.caught = true;
  }
  // the C++: double bit for bit; float within the bound up to the first trip
  // of either, both at 0 V after it (the Kalman filter has no a-priori bound)
  const bool bounded = cp.estimator == EstimatorKind::kFilters;
  const std::vector<double> bounds =
      is_double || !bounded ? std::vector<double>() : codegen::FloatBounds(cp, cpp_out);
  for (std::size_t k = 0; k < cpp_u.size(); ++k) {
    const long kk = static_cast<long>(k);
    if (is_double) {
      if (SameBits(target_u[k], cpp_u[k])) {
        ++res.equal_cpp;
      } else {
        mismatch(kk, "cpp", "u_v", target_u[k], cpp_u[k], 0.0);
      }
    } else if (bounded) {
      // after a trip of either: both at 0 V, or (one tripped a period
      // before the other) the commands before the limits within the bound
      const bool within = std::abs(target_uc[k] - cpp_out[k].u_v) <= bounds[k];
      if (within || (either_tripped[k] && target_u[k] == 0.0 && cpp_u[k] == 0.0)) {
        ++res.equal_cpp;
      } else {
        mismatch(kk, "cpp", "u_controller_v", target_uc[k], cpp_out[k].u_v, bounds[k]);
      }
    }
  }
  if (!is_double && !bounded) res.equal_cpp = -1;  // not assessed: no bound

  cpdip_fw_pil_message finish{};
  finish.type = CPDIP_FW_PIL_FINISH;
  target.Send(finish);
  res.stack_bytes = target.Receive(CPDIP_FW_PIL_REPORT, "awaiting the report").stack_used;
  emulator.Wait(5.0);
  res.instructions_mean = res.periods > 0 ? instructions_sum / res.periods : 0.0;
  res.trip = last_trip;
  res.trip_name = std::string(TripName(last_trip));
  res.balanced = !res.fell && last_trip == 0 && (!res.swingup || res.caught);
  res.summary = recorder.Finish(res.fell, ts);
  res.trajectory = std::move(recorder.samples());
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return res;
}

}  // namespace cpdip::cli

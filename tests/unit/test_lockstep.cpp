// The serial line carries the loop exactly as UDP does: the same seeded rig
// and the same controller, stepped in lockstep by this thread (the rig's
// firmware period, then the runner's), once over a UDP socket on loopback
// and once over a pseudo-terminal pair, each through the classes `cpdip run`
// and `cpdip plant serve` use (UdpPlant and SerialPlant on the runner's
// side; the firmware's host port, its period and cpdip_fw_hal_join on the
// rig's). Lockstep takes the machine's timing out, so the two loops' commands
// must be equal bit for bit, and equal to a third loop with no link at all
// (the rig and the controller called in turn, the command rounded to the
// wire's float as the rig's drive receives it).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/runtime/serial.hpp"
#include "cpdip/runtime/udp.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip_fw/hal.h"
#include "cpdip_fw/plant.h"
#include "serial.h"  // the firmware's host port (firmware/ports/host)
#include "udp.h"

namespace cpdip {
namespace {

using namespace std::chrono_literals;

// the simulated rig as a board's encoders and drive (as `plant serve`'s,
// written out again here: counts from the encoders' power-up zeros; held
// still until the firmware's first armed command releases it)
struct Board {
  SimulatedPlant plant;
  const cpdip_fw_plant* fw;
  Eigen::Vector3d res, zero;
  double ts;
  cpdip_fw_hal hal{};
  Board(const SimulatedPlantParams& p, const State& x0, const cpdip_fw_plant* f, double period)
      : plant(p, x0), fw(f), ts(period) {
    const ControllerParams e = ControllerParams::FromRig(p.rig);
    res = e.resolution;
    zero = e.zero_counts;
    hal.context = this;
    hal.read_encoders = [](void* c, std::int32_t counts[3]) {
      Board& b = *static_cast<Board*>(c);
      const Measurement m = b.plant.Read();
      for (int i = 0; i < 3; ++i) {
        counts[i] = static_cast<std::int32_t>(std::round(m.positions[i] / b.res[i]) - b.zero[i]);
      }
      return static_cast<int>(CPDIP_FW_OK);
    };
    hal.write_drive = [](void* c, float volts) {
      Board& b = *static_cast<Board*>(c);
      b.plant.Write(static_cast<double>(volts));
      if (b.fw->released) {
        b.plant.Advance(b.ts);
      } else {
        b.plant.Hold(b.ts);
      }
      return static_cast<int>(CPDIP_FW_OK);
    };
    hal.now_ns = [](void* c) {
      return static_cast<std::uint64_t>(std::llround(static_cast<Board*>(c)->plant.time() * 1e9));
    };
  }
};

// A link that hands the rig's period exactly one datagram: the test waits
// (bounded) for the next whole one to arrive on the real link before the
// period runs, so a frame still on its way never shifts the loop by a period.
struct OneDatagram {
  cpdip_fw_link inner;
  std::array<std::uint8_t, 256> buf{};
  long n = CPDIP_FW_E_EMPTY;
  cpdip_fw_peer from{};
  bool Await() {
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (std::chrono::steady_clock::now() < until) {
      n = inner.receive(inner.context, buf.data(), buf.size(), &from);
      if (n >= 0) return true;
      std::this_thread::sleep_for(20us);
    }
    return false;
  }
  cpdip_fw_link AsLink() {
    cpdip_fw_link l;
    l.context = this;
    l.receive = [](void* c, std::uint8_t* out, std::size_t cap, cpdip_fw_peer* peer) -> long {
      OneDatagram& d = *static_cast<OneDatagram*>(c);
      if (d.n < 0) return CPDIP_FW_E_EMPTY;
      const long got = d.n;
      std::memcpy(out, d.buf.data(), std::min<std::size_t>(cap, static_cast<std::size_t>(got)));
      *peer = d.from;
      d.n = CPDIP_FW_E_EMPTY;
      return got;
    };
    l.send = [](void* c, const cpdip_fw_peer* to, const std::uint8_t* bytes, std::size_t len) {
      OneDatagram& d = *static_cast<OneDatagram*>(c);
      return d.inner.send(d.inner.context, to, bytes, len);
    };
    return l;
  }
};

struct Loop {
  std::vector<double> commands;  // each period's, from the controller
  State final_state = State::Zero();
};

// `periods` periods of fig6: the runner's side `runner` (already connected)
// against the rig's firmware period over `rig_link`
Loop Lockstep(rt::ProtocolPlant& runner, cpdip_fw_link rig_link, int periods) {
  const Scenario s = PresetScenario("fig6");
  const rt::RunnerConfig cfg = docs::RunnerConfigFor(s.config);
  const double ts = cfg.controller.period_s;
  cpdip_fw_plant fw;
  const cpdip_fw_plant_config fc{20u, static_cast<float>(s.config.rig.actuator.max_voltage_v)};
  EXPECT_EQ(cpdip_fw_plant_init(&fw, &fc), CPDIP_FW_OK);
  Board board(EffectivePlantParams(s.config), s.config.x0, &fw, ts);
  OneDatagram one{rig_link};
  cpdip_fw_joined joined;
  cpdip_fw_hal hal;
  cpdip_fw_hal_join(&joined, one.AsLink(), &board.hal, &hal);
  Controller controller(cfg.controller);
  Loop out;
  runner.Begin(rt::NowNs());
  runner.SetArmed(false);
  runner.Write(0.0);  // the first command: the runner becomes the rig's peer
  for (int k = 0; k < periods; ++k) {
    if (!one.Await()) {
      ADD_FAILURE() << "period " << k << ": no command reached the rig within 5 s";
      return out;
    }
    EXPECT_EQ(cpdip_fw_serve_period(&fw, &hal, static_cast<std::uint64_t>(k), nullptr),
              CPDIP_FW_OK);
    Measurement m;
    const auto until = std::chrono::steady_clock::now() + 5s;
    for (m = runner.Read(); !runner.fresh(); m = runner.Read()) {
      if (std::chrono::steady_clock::now() > until) {
        ADD_FAILURE() << "period " << k << ": no measurement reached the runner within 5 s";
        return out;
      }
      std::this_thread::sleep_for(20us);
    }
    m.t_s = k * ts;  // the loop's clock, not the runner's wall clock
    if (k == 0) controller.Reset(m);
    const double u = controller.Step(m).u_v;
    out.commands.push_back(u);
    runner.SetArmed(true);
    runner.Write(u);
  }
  out.final_state = board.plant.state();
  return out;
}

// the same loop with no link: the rig's period as the firmware runs it
// (the command held, the rig advanced, the encoders read), the controller
// on the counts, the command rounded to the datagram's float
Loop InProcess(int periods) {
  const Scenario s = PresetScenario("fig6");
  const rt::RunnerConfig cfg = docs::RunnerConfigFor(s.config);
  const double ts = cfg.controller.period_s;
  SimulatedPlant plant(EffectivePlantParams(s.config), s.config.x0);
  const ControllerParams e = ControllerParams::FromRig(s.config.rig);
  const double vmax = s.config.rig.actuator.max_voltage_v;
  Controller controller(cfg.controller);
  Loop out;
  double drive = 0.0;
  for (int k = 0; k < periods; ++k) {
    plant.Write(drive);
    if (k == 0) {
      plant.Hold(ts);  // disarmed: the operator's hand
    } else {
      plant.Advance(ts);
    }
    const Measurement read = plant.Read();
    Measurement m;
    m.in_counts = true;
    for (int i = 0; i < 3; ++i) {
      m.positions[i] = static_cast<std::int32_t>(std::round(read.positions[i] / e.resolution[i]) -
                                                 e.zero_counts[i]);
    }
    m.t_s = k * ts;
    if (k == 0) controller.Reset(m);
    const double u = controller.Step(m).u_v;
    out.commands.push_back(u);
    drive = std::clamp(static_cast<double>(static_cast<float>(u)), -vmax, vmax);
  }
  out.final_state = plant.state();
  return out;
}

constexpr int kPeriods = 3000;  // 3 s of fig6: its switch-on transient and the settling

Loop OverUdp() {
  cpdip_fw_udp rig{-1};
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(cpdip_fw_udp_open(&rig, &a, sizeof a), 0);
  rt::UdpPlant runner(
      rt::ParseEndpoint("127.0.0.1:" + std::to_string(cpdip_fw_udp_port(&rig)), "the test's rig"));
  Loop l = Lockstep(runner, cpdip_fw_udp_as_link(&rig), kPeriods);
  cpdip_fw_udp_close(&rig);
  return l;
}

Loop OverSerial() {
  int master = -1, slave = -1;
  std::array<char, 128> name{};
  EXPECT_EQ(openpty(&master, &slave, name.data(), nullptr, nullptr), 0);
  // the rig on the master: the host port's serial link on that descriptor
  // (cpdip_fw_serial_open needs a path, which a master has not; the slave's
  // termios, raw, is what the runner's SerialPlant sets)
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  cpdip_fw_serial rig;
  std::memset(&rig, 0, sizeof rig);
  rig.fd = master;
  cpdip_fw_deframer_reset(&rig.deframer);
  Loop l;
  {
    rt::SerialPlant runner(
        rt::SerialLine{name.data(), 921600, std::string("serial:") + name.data()});
    l = Lockstep(runner, cpdip_fw_serial_as_link(&rig), kPeriods);
  }
  close(master);
  close(slave);
  return l;
}

TEST(Lockstep, TheSerialLoopsCommandsAreTheUdpLoopsAndTheInProcessLoopsBitForBit) {
  const Loop udp = OverUdp();
  const Loop serial = OverSerial();
  const Loop alone = InProcess(kPeriods);
  ASSERT_EQ(udp.commands.size(), static_cast<std::size_t>(kPeriods));
  ASSERT_EQ(serial.commands.size(), static_cast<std::size_t>(kPeriods));
  ASSERT_EQ(alone.commands.size(), static_cast<std::size_t>(kPeriods));
  for (int k = 0; k < kPeriods; ++k) {
    ASSERT_EQ(std::memcmp(&serial.commands[k], &udp.commands[k], sizeof(double)), 0)
        << "period " << k << ": serial " << serial.commands[k] << " V, UDP " << udp.commands[k]
        << " V";
    ASSERT_EQ(std::memcmp(&udp.commands[k], &alone.commands[k], sizeof(double)), 0)
        << "period " << k << ": UDP " << udp.commands[k] << " V, no link " << alone.commands[k]
        << " V";
  }
  EXPECT_EQ(std::memcmp(serial.final_state.data(), udp.final_state.data(), sizeof(State)), 0);
  // and the loop balanced: fig6 settles to within a degree of upright
  // (the paper's Fig. 6 settles in about 2 s)
  EXPECT_LT(std::abs(serial.final_state[1]), 1.0 * std::numbers::pi / 180) << serial.final_state;
  EXPECT_LT(std::abs(serial.final_state[2]), 1.0 * std::numbers::pi / 180) << serial.final_state;
  // (the command moved: a loop stuck at 0 V would also agree with itself)
  const auto [lo, hi] = std::minmax_element(udp.commands.begin(), udp.commands.end());
  EXPECT_GT(*hi - *lo, 0.5) << "the commands stayed within " << *lo << " .. " << *hi << " V";
}

}  // namespace
}  // namespace cpdip

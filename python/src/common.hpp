#pragma once
// What the binding files share: nlohmann::json to Python objects, the checks
// that turn bad arguments into cpdip.InputError (a ValueError) with the
// program's kind of message, and numpy views without copies.

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "cpdip/core/types.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::py {

namespace pyb = pybind11;

/// The Python type's name of `v`, for messages.
std::string TypeName(const pyb::handle& v);

/// A JSON document as Python's dict, list, str, int, float, bool and None.
pyb::object FromJson(const nlohmann::json& j);

/// A 6-vector from any sequence or array of 6 finite numbers; InputError
/// naming `what` otherwise.
State ToState(const pyb::handle& v, std::string_view what);
/// A square n x n matrix of finite numbers (n = 0: any size).
Eigen::MatrixXd ToMatrix(const pyb::handle& v, std::string_view what, Eigen::Index rows = -1,
                         Eigen::Index cols = -1);
/// A finite number; InputError naming `what` otherwise.
double ToFinite(const pyb::handle& v, std::string_view what);
/// A whole number (an int, or a number with a whole value; not a bool);
/// InputError naming `what`, `expected` and the value otherwise.
long ToWholeNumber(const pyb::handle& v, std::string_view what, std::string_view expected);
/// `count` whole numbers (ints, or numbers with whole values; not bools)
/// from a sequence; InputError naming `what`, `expected` and the value
/// otherwise (never pybind11's "Unable to cast").
std::vector<long> ToWholeNumbers(const pyb::handle& v, std::string_view what, std::size_t count,
                                 std::string_view expected);
/// `count` strings from a sequence (a str alone is not one); InputError
/// naming `what` and `expected` otherwise.
std::vector<std::string> ToStrings(const pyb::handle& v, std::string_view what, std::size_t count,
                                   std::string_view expected);

/// The rig of an argument: a cpdip.Rig, a path to a rig file (str or
/// os.PathLike), or None (the built-in rig).
Rig ToRig(const pyb::handle& v);

/// A read-only view of a rig another object holds (Model.rig, Scenario.rig,
/// the environment's rig): a cpdip.Rig whose keys read as any rig's, and
/// whose assignments raise cpdip.InputError saying `how` to change it
/// instead (a copy() is an ordinary Rig), never an edit silently lost.
struct FrozenRig : Rig {
  FrozenRig(const Rig& rig, std::string how_to_change) : Rig(rig), how(std::move(how_to_change)) {}
  std::string how;
};
/// Model.rig's, Scenario.rig's: a FrozenRig of `rig`
std::shared_ptr<FrozenRig> Frozen(const Rig& rig, std::string how_to_change);

/// A numpy copy of a matrix or vector that refuses element assignment
/// (ValueError: assignment destination is read-only): what a property
/// returns, so that `s.gain[0, 1] = 1` raises instead of editing a copy.
template <class M>
pyb::array ReadOnly(const M& m) {
  pyb::array a = pyb::cast(m);
  a.attr("setflags")(pyb::arg("write") = false);
  return a;
}

/// The `progress=` argument of the long calls: None (nothing), True (a line on
/// stderr), or a callable(done, total), total None when not known ahead.
/// Counter() goes to the library (increments, from any thread); Show() runs
/// on the interpreter's thread between RunInterruptible's checks, Finish()
/// once at the end.
class ProgressArg {
 public:
  ProgressArg(const pyb::object& progress, std::string label,
              std::optional<std::size_t> total = std::nullopt);
  std::function<void(std::size_t)> Counter() {
    return [this](std::size_t n) { done_.fetch_add(n, std::memory_order_relaxed); };
  }
  void Show();
  void Finish();

 private:
  pyb::object callback_;
  bool bar_ = false;
  std::string label_;
  std::optional<std::size_t> total_;
  std::atomic<std::size_t> done_{0};
  std::size_t shown_ = 0;
};

/// The scenario of an argument: a preset's name, a scenario file's path or a
/// cpdip.Scenario (None: fig6).
Scenario ToScenario(const pyb::handle& v);
/// What simulate, batch, roa, ... share: params (a rig under the scenario's
/// gain), gain, x0, duration, ideal, seed, applied as the program's options.
void Prepare(Scenario& s, const pyb::object& params, const pyb::object& gain, const pyb::object& x0,
             const pyb::object& duration, bool ideal, const pyb::object& seed);

/// Runs `work` with the GIL released, checking every 50 ms for Ctrl-C
/// (PyErr_CheckSignals); on KeyboardInterrupt sets *stop, waits for the work
/// to end and returns true (the KeyboardInterrupt cleared). `tick` runs on
/// the calling thread with the GIL, between the checks (progress); a
/// KeyboardInterrupt raised in it is the same interruption; any other
/// exception of it sets *stop, waits for the work and is rethrown.
template <class Work, class Tick>
bool RunInterruptible(Work&& work, std::atomic<bool>* stop, Tick&& tick) {
  std::atomic<bool> done{false};
  std::exception_ptr error;
  bool interrupted = false;
  std::thread worker([&] {
    try {
      work();
    } catch (...) {
      error = std::current_exception();
    }
    done.store(true, std::memory_order_release);
  });
  while (!done.load(std::memory_order_acquire)) {
    {
      pyb::gil_scoped_release release;
      for (int i = 0; i < 50 && !done.load(std::memory_order_acquire); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    if (!interrupted && PyErr_CheckSignals() != 0) {
      if (!PyErr_ExceptionMatches(PyExc_KeyboardInterrupt)) {
        // another signal handler's exception: stop, then raise it
        stop->store(true);
        pyb::gil_scoped_release release;
        worker.join();
        throw pyb::error_already_set();
      }
      PyErr_Clear();
      interrupted = true;
      stop->store(true);
    }
    try {
      tick();
    } catch (pyb::error_already_set& e) {
      // Ctrl-C while the tick ran Python (a progress callback): the same
      // interruption as one seen between the checks, not the tick's failure
      if (!e.matches(PyExc_KeyboardInterrupt)) {
        stop->store(true);
        {
          pyb::gil_scoped_release release;
          worker.join();
        }
        throw;
      }
      interrupted = true;
      stop->store(true);
    } catch (...) {
      // the tick's own exception (a progress callback that raised, or was
      // called with the wrong arguments): the workers stopped and joined,
      // then it reaches the caller as it was raised
      stop->store(true);
      {
        pyb::gil_scoped_release release;
        worker.join();
      }
      throw;
    }
  }
  worker.join();
  if (error) std::rethrow_exception(error);
  return interrupted;
}

void BindRig(pyb::module_& m);
void BindModel(pyb::module_& m);
void BindDesign(pyb::module_& m);
void BindSim(pyb::module_& m);
void BindReach(pyb::module_& m);
void BindEnv(pyb::module_& m);
void BindRun(pyb::module_& m);

}  // namespace cpdip::py

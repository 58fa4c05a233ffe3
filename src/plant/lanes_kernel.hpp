#pragma once
// The lane kernel, written once over an xsimd batch type and instantiated by
// lanes_sse2.cpp, lanes_avx2.cpp and lanes_avx512.cpp. The expressions are
// EulerLagrangeModel::Derivative's and Rk4Step's, in their order of
// operations (C++ evaluates a * b + c * d + e as ((a * b) + (c * d)) + e).

#include <xsimd/xsimd.hpp>

#include "cpdip/model/euler_lagrange.hpp"
#include "lanes.hpp"

namespace cpdip::lanes {

template <class B, class SinCos>
struct Kernel {
  static constexpr int kWidth = static_cast<int>(B::size);
  static constexpr int kRegs = kLanes / kWidth;

  struct Coeffs {
    B m, a, b, c, j12, j2, k1, k2, d00, d11, d12, d22;
  };
  struct St {
    B v[6];
  };

  struct Trig {
    B s1, c1, s2, c2;
  };

  // EulerLagrangeModel::Derivative with the trig given, lane for lane
  static St Derivative(const Coeffs& k, const St& x, const B& force, const Trig& t) {
    const B s1 = t.s1, c1 = t.c1, s2 = t.s2, c2 = t.c2;
    const B s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
    const B w0 = x.v[3], w1 = x.v[4], w2 = x.v[5], w12 = w1 + w2;
    const B two(2.0), one(1.0);

    const B m00 = k.m;
    const B m01 = -(k.a * c1 + k.b * c12);
    const B m02 = -k.b * c12;
    const B m11 = k.j12 + two * k.c * c2;
    const B m12 = k.j2 + k.c * c2;
    const B m22 = k.j2;

    const B r0 = force - k.d00 * w0 - (k.a * s1 * w1 * w1 + k.b * s12 * w12 * w12);
    const B r1 =
        -(k.d11 * w1 + k.d12 * w2) + k.c * s2 * (two * w1 * w2 + w2 * w2) + k.k1 * s1 + k.k2 * s12;
    const B r2 = -(k.d12 * w1 + k.d22 * w2) - k.c * s2 * w1 * w1 + k.k2 * s12;

    const B a00 = m11 * m22 - m12 * m12;
    const B a01 = m02 * m12 - m01 * m22;
    const B a02 = m01 * m12 - m02 * m11;
    const B a11 = m00 * m22 - m02 * m02;
    const B a12 = m01 * m02 - m00 * m12;
    const B a22 = m00 * m11 - m01 * m01;
    const B inv_det = one / (m00 * a00 + m01 * a01 + m02 * a02);

    St d;
    d.v[0] = w0;
    d.v[1] = w1;
    d.v[2] = w2;
    d.v[3] = (a00 * r0 + a01 * r1 + a02 * r2) * inv_det;
    d.v[4] = (a01 * r0 + a11 * r1 + a12 * r2) * inv_det;
    d.v[5] = (a02 * r0 + a12 * r1 + a22 * r2) * inv_det;
    return d;
  }

  // detail::ShiftTrig of euler_lagrange.hpp, lane for lane
  static void Shift(const B& s, const B& c, const B& d, B& s_out, B& c_out) {
    const B d2 = d * d;
    const B sd = d + d * (d2 * (B(kSin3) + d2 * (B(kSin5) + d2 * B(kSin7))));
    const B cd = B(1.0) + d2 * (B(kCos2) + d2 * (B(kCos4) + d2 * B(kCos6)));
    s_out = s * cd + c * sd;
    c_out = c * cd - s * sd;
  }

  // detail::ShiftOrCompute of euler_lagrange.hpp: t shifted by d where both
  // increments are within kTrigShiftLimit, else SLEEF's of the angles th
  static Trig ShiftOrCompute(const Trig& t0, const B& d1, const B& d2, const B& th1, const B& th2,
                             const SinCos& sincos) {
    Trig t;
    Shift(t0.s1, t0.c1, d1, t.s1, t.c1);
    Shift(t0.s2, t0.c2, d2, t.s2, t.c2);
    const B limit(kTrigShiftLimit);
    const auto shifted = (xsimd::abs(d1) <= limit) && (xsimd::abs(d2) <= limit);
    if (!xsimd::all(shifted)) {
      Trig direct;
      sincos(th1, direct.s1, direct.c1);
      sincos(th2, direct.s2, direct.c2);
      t.s1 = xsimd::select(shifted, t.s1, direct.s1);
      t.c1 = xsimd::select(shifted, t.c1, direct.c1);
      t.s2 = xsimd::select(shifted, t.s2, direct.s2);
      t.c2 = xsimd::select(shifted, t.c2, direct.c2);
    }
    return t;
  }

  // Rk4StepConstantForce's stage (ShiftedStage): y = x + a k, its trig
  // shifted from t0's
  static St Stage(const Coeffs& k, const St& x, const B& f, const Trig& t0, const St& kp,
                  const B& a, const SinCos& sincos) {
    St y;
    for (int i = 0; i < 6; ++i) y.v[i] = x.v[i] + a * kp.v[i];
    const Trig t = ShiftOrCompute(t0, a * kp.v[1], a * kp.v[2], y.v[1], y.v[2], sincos);
    return Derivative(k, y, f, t);
  }

  // the registers advance stage by stage together, so that the CPU overlaps
  // their dependency chains
  static void Run(Block& blk, double h, int substeps, const SinCos& sincos) {
    Coeffs k[kRegs];
    B f[kRegs];
    St x[kRegs];
    Trig t[kRegs];  // the carried sin/cos of x
    for (int g = 0; g < kRegs; ++g) {
      const int o = g * kWidth;
      const auto ld = [&](const double* p) { return B::load_aligned(p + o); };
      k[g] =
          Coeffs{ld(blk.coef[kMass]), ld(blk.coef[kA]),   ld(blk.coef[kB]),   ld(blk.coef[kC]),
                 ld(blk.coef[kJ12]),  ld(blk.coef[kJ2]),  ld(blk.coef[kK1]),  ld(blk.coef[kK2]),
                 ld(blk.coef[kD00]),  ld(blk.coef[kD11]), ld(blk.coef[kD12]), ld(blk.coef[kD22])};
      f[g] = ld(blk.force);
      for (int i = 0; i < 6; ++i) x[g].v[i] = ld(blk.x[i]);
      t[g] = Trig{ld(blk.trig[kS1]), ld(blk.trig[kC1]), ld(blk.trig[kS2]), ld(blk.trig[kC2])};
    }
    const B half_h(0.5 * h), hh(h), sixth_h(h / 6.0), two(2.0);
    for (int s = 0; s < substeps; ++s) {
      // the base of the next step's sin/cos: at the period's first step the
      // exact one of its start, then the carried one
      Trig base[kRegs];
      St k1[kRegs], k2[kRegs], k3[kRegs], k4[kRegs];
      for (int g = 0; g < kRegs; ++g) {
        if (s == 0) {
          sincos(x[g].v[1], base[g].s1, base[g].c1);
          sincos(x[g].v[2], base[g].s2, base[g].c2);
        } else {
          base[g] = t[g];
        }
      }
      for (int g = 0; g < kRegs; ++g) k1[g] = Derivative(k[g], x[g], f[g], t[g]);
      for (int g = 0; g < kRegs; ++g) k2[g] = Stage(k[g], x[g], f[g], t[g], k1[g], half_h, sincos);
      for (int g = 0; g < kRegs; ++g) k3[g] = Stage(k[g], x[g], f[g], t[g], k2[g], half_h, sincos);
      for (int g = 0; g < kRegs; ++g) k4[g] = Stage(k[g], x[g], f[g], t[g], k3[g], hh, sincos);
      for (int g = 0; g < kRegs; ++g) {
        St next;
        for (int i = 0; i < 6; ++i) {
          next.v[i] =
              x[g].v[i] + sixth_h * (k1[g].v[i] + two * k2[g].v[i] + two * k3[g].v[i] + k4[g].v[i]);
        }
        t[g] = ShiftOrCompute(base[g], next.v[1] - x[g].v[1], next.v[2] - x[g].v[2], next.v[1],
                              next.v[2], sincos);
        x[g] = next;
      }
    }
    for (int g = 0; g < kRegs; ++g) {
      for (int i = 0; i < 6; ++i) x[g].v[i].store_aligned(blk.x[i] + g * kWidth);
      t[g].s1.store_aligned(blk.trig[kS1] + g * kWidth);
      t[g].c1.store_aligned(blk.trig[kC1] + g * kWidth);
      t[g].s2.store_aligned(blk.trig[kS2] + g * kWidth);
      t[g].c2.store_aligned(blk.trig[kC2] + g * kWidth);
    }
  }
};

}  // namespace cpdip::lanes

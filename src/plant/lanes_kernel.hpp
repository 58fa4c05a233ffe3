#pragma once
// The lane kernel, written once over N registers of an xsimd batch type and
// instantiated by lanes_sse2.cpp, lanes_avx2.cpp and lanes_avx512.cpp. The
// expressions are EulerLagrangeModel::Derivative's and Rk4Step's, in their
// order of operations (C++ evaluates a * b + c * d + e as ((a * b) + (c *
// d)) + e).

#include <iterator>
#include <xsimd/xsimd.hpp>

#include "cpdip/model/euler_lagrange.hpp"
#include "lanes.hpp"

namespace cpdip::lanes {

// N registers of the batch type R as one value, every operation done to each
// register in turn, so that N chains of dependent operations run side by
// side: the compiler otherwise emits one register's whole stage before the
// next one's. AVX-512 takes N = 2 (6% faster than 1 in BM_Batch1024OneThread;
// 4 spills and is slower); AVX2 and SSE2, with 16 registers, take N = 1.
template <class R, int N>
struct Multi {
  static constexpr int kSize = static_cast<int>(R::size) * N;
  R r[N];

  Multi() = default;
  explicit Multi(double v) {
    for (int i = 0; i < N; ++i) r[i] = R(v);
  }
  [[gnu::always_inline]] static Multi Load(const double* p) {
    Multi m;
    for (int i = 0; i < N; ++i) m.r[i] = R::load_aligned(p + i * R::size);
    return m;
  }
  [[gnu::always_inline]] void Store(double* p) const {
    for (int i = 0; i < N; ++i) r[i].store_aligned(p + i * R::size);
  }
};

template <class R, int N>
struct MultiBool {
  typename R::batch_bool_type r[N];
};

template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> operator+(const Multi<R, N>& a, const Multi<R, N>& b) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = a.r[i] + b.r[i];
  return o;
}
template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> operator-(const Multi<R, N>& a, const Multi<R, N>& b) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = a.r[i] - b.r[i];
  return o;
}
template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> operator*(const Multi<R, N>& a, const Multi<R, N>& b) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = a.r[i] * b.r[i];
  return o;
}
template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> operator/(const Multi<R, N>& a, const Multi<R, N>& b) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = a.r[i] / b.r[i];
  return o;
}
template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> operator-(const Multi<R, N>& a) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = -a.r[i];
  return o;
}
// |a| <= b && |c| <= b, lane for lane
template <class R, int N>
[[gnu::always_inline]] inline MultiBool<R, N> BothWithin(const Multi<R, N>& a, const Multi<R, N>& c,
                                                         const Multi<R, N>& b) {
  MultiBool<R, N> o;
  for (int i = 0; i < N; ++i)
    o.r[i] = (xsimd::abs(a.r[i]) <= b.r[i]) && (xsimd::abs(c.r[i]) <= b.r[i]);
  return o;
}
template <class R, int N>
[[gnu::always_inline]] inline bool All(const MultiBool<R, N>& m) {
  bool all = true;
  for (int i = 0; i < N; ++i) all = all && xsimd::all(m.r[i]);
  return all;
}
template <class R, int N>
[[gnu::always_inline]] inline Multi<R, N> Select(const MultiBool<R, N>& m, const Multi<R, N>& a,
                                                 const Multi<R, N>& b) {
  Multi<R, N> o;
  for (int i = 0; i < N; ++i) o.r[i] = xsimd::select(m.r[i], a.r[i], b.r[i]);
  return o;
}

// B: a Multi; SinCos: sin and cos of one register of it (SLEEF)
template <class B, class SinCos>
struct Kernel {
  static constexpr int kWidth = B::kSize;
  static constexpr int kRegs = kLanes / kWidth;
  static_assert(kRegs * kWidth == kLanes);

  // sin and cos of every register of x
  [[gnu::always_inline]] static void SinCosAll(const SinCos& sincos, const B& x, B& s, B& c) {
    for (int i = 0; i < static_cast<int>(std::size(x.r)); ++i) sincos(x.r[i], s.r[i], c.r[i]);
  }

  struct Coeffs {
    B m, a, b, c, two_c, j12, j2, m_j2, k1, k2, d00, d11, d12, d22;
  };
  struct St {
    B v[6];
  };

  struct Trig {
    B s1, c1, s2, c2;
  };

  // EulerLagrangeModel::Derivative with the trig given, lane for lane
  [[gnu::always_inline]] static St Derivative(const Coeffs& k, const St& x, const B& force,
                                              const Trig& t) {
    const B s1 = t.s1, c1 = t.c1, s2 = t.s2, c2 = t.c2;
    const B s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
    const B w0 = x.v[3], w1 = x.v[4], w2 = x.v[5], w12 = w1 + w2;

    const B m02 = -(k.b * c12);
    const B m01 = m02 - k.a * c1;
    const B m11 = k.j12 + k.two_c * c2;
    const B m12 = k.j2 + k.c * c2;

    const B w1w1 = w1 * w1, cs2 = k.c * s2, gs12 = k.k2 * s12;
    const B r0 = force - k.d00 * w0 - (k.a * s1 * w1w1 + k.b * s12 * (w12 * w12));
    const B r1 = -(k.d11 * w1 + k.d12 * w2) + cs2 * (w2 * (w1 + w1 + w2)) + k.k1 * s1 + gs12;
    const B r2 = -(k.d12 * w1 + k.d22 * w2) - cs2 * w1w1 + gs12;

    const B a00 = m11 * k.j2 - m12 * m12;
    const B a01 = m02 * m12 - m01 * k.j2;
    const B a02 = m01 * m12 - m02 * m11;
    const B a11 = k.m_j2 - m02 * m02;
    const B a12 = m01 * m02 - k.m * m12;
    const B a22 = k.m * m11 - m01 * m01;
    const B inv_det = B(1.0) / (k.m * a00 + m01 * a01 + m02 * a02);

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
  [[gnu::always_inline]] static void Shift(const B& s, const B& c, const B& d, B& s_out, B& c_out) {
    const B d2 = d * d;
    const B d4 = d2 * d2;
    const B sd = d + (d * d2) * ((B(kSin3) + d2 * B(kSin5)) + d4 * B(kSin7));
    const B cd = (B(1.0) + d2 * B(kCos2)) + d4 * (B(kCos4) + d2 * B(kCos6));
    s_out = s * cd + c * sd;
    c_out = c * cd - s * sd;
  }

  // detail::ShiftOrCompute of euler_lagrange.hpp: t shifted by d where both
  // increments are within kTrigShiftLimit, else SLEEF's of the angles th
  [[gnu::always_inline]] static Trig ShiftOrCompute(const Trig& t0, const B& d1, const B& d2,
                                                    const B& th1, const B& th2,
                                                    const SinCos& sincos) {
    Trig t;
    Shift(t0.s1, t0.c1, d1, t.s1, t.c1);
    Shift(t0.s2, t0.c2, d2, t.s2, t.c2);
    const auto shifted = BothWithin(d1, d2, B(kTrigShiftLimit));
    if (!All(shifted)) {
      Trig direct;
      SinCosAll(sincos, th1, direct.s1, direct.c1);
      SinCosAll(sincos, th2, direct.s2, direct.c2);
      t.s1 = Select(shifted, t.s1, direct.s1);
      t.c1 = Select(shifted, t.c1, direct.c1);
      t.s2 = Select(shifted, t.s2, direct.s2);
      t.c2 = Select(shifted, t.c2, direct.c2);
    }
    return t;
  }

  // Rk4StepConstantForce's stage (ShiftedStage): y = x + a k, its trig
  // shifted from t0's
  [[gnu::always_inline]] static St Stage(const Coeffs& k, const St& x, const B& f, const Trig& t0,
                                         const St& kp, const B& a, const SinCos& sincos) {
    St y;
    for (int i = 0; i < 6; ++i) y.v[i] = x.v[i] + a * kp.v[i];
    const Trig t = ShiftOrCompute(t0, a * kp.v[1], a * kp.v[2], y.v[1], y.v[2], sincos);
    return Derivative(k, y, f, t);
  }

  static Coeffs LoadCoeffs(const Block& blk, int o) {
    const auto ld = [&](const double* p) { return B::Load(p + o); };
    return Coeffs{ld(blk.coef[kMass]), ld(blk.coef[kA]),      ld(blk.coef[kB]),
                  ld(blk.coef[kC]),    ld(blk.coef[kTwoC]),   ld(blk.coef[kJ12]),
                  ld(blk.coef[kJ2]),   ld(blk.coef[kMassJ2]), ld(blk.coef[kK1]),
                  ld(blk.coef[kK2]),   ld(blk.coef[kD00]),    ld(blk.coef[kD11]),
                  ld(blk.coef[kD12]),  ld(blk.coef[kD22])};
  }

  // the derivative of every lane at its x (Derivative with SLEEF's sin, cos)
  static void Evaluate(Block& blk, const SinCos& sincos) {
    for (int g = 0; g < kRegs; ++g) {
      const int o = g * kWidth;
      const Coeffs k = LoadCoeffs(blk, o);
      St x;
      for (int i = 0; i < 6; ++i) x.v[i] = B::Load(blk.x[i] + o);
      Trig t;
      SinCosAll(sincos, x.v[1], t.s1, t.c1);
      SinCosAll(sincos, x.v[2], t.s2, t.c2);
      const St d = Derivative(k, x, B::Load(blk.force + o), t);
      for (int i = 0; i < 6; ++i) d.v[i].Store(blk.xdot[i] + o);
    }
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
      const auto ld = [&](const double* p) { return B::Load(p + o); };
      k[g] =
          Coeffs{ld(blk.coef[kMass]), ld(blk.coef[kA]),   ld(blk.coef[kB]),   ld(blk.coef[kC]),
                 ld(blk.coef[kTwoC]), ld(blk.coef[kJ12]), ld(blk.coef[kJ2]),  ld(blk.coef[kMassJ2]),
                 ld(blk.coef[kK1]),   ld(blk.coef[kK2]),  ld(blk.coef[kD00]), ld(blk.coef[kD11]),
                 ld(blk.coef[kD12]),  ld(blk.coef[kD22])};
      f[g] = ld(blk.force);
      for (int i = 0; i < 6; ++i) x[g].v[i] = ld(blk.x[i]);
      t[g] = Trig{ld(blk.trig[kS1]), ld(blk.trig[kC1]), ld(blk.trig[kS2]), ld(blk.trig[kC2])};
    }
    const B half_h(0.5 * h), hh(h), sixth_h(h / 6.0), two(2.0);
    for (int s = 0; s < substeps; ++s) {
      // the base of the next step's sin/cos: at the period's first step the
      // exact one of its start, then the carried one
      Trig base[kRegs];
      // the stages' k, and their sum k1 + 2 k2 + 2 k3 + k4 as it grows
      // (the same additions in the same order as all at once, with a
      // quarter of the values to keep)
      St kp[kRegs], sum[kRegs];
      for (int g = 0; g < kRegs; ++g) {
        if (s == 0) {
          SinCosAll(sincos, x[g].v[1], base[g].s1, base[g].c1);
          SinCosAll(sincos, x[g].v[2], base[g].s2, base[g].c2);
        } else {
          base[g] = t[g];
        }
      }
      for (int g = 0; g < kRegs; ++g) {
        kp[g] = Derivative(k[g], x[g], f[g], t[g]);
        sum[g] = kp[g];
      }
      for (int g = 0; g < kRegs; ++g) {
        kp[g] = Stage(k[g], x[g], f[g], t[g], kp[g], half_h, sincos);
        for (int i = 0; i < 6; ++i) sum[g].v[i] = sum[g].v[i] + two * kp[g].v[i];
      }
      for (int g = 0; g < kRegs; ++g) {
        kp[g] = Stage(k[g], x[g], f[g], t[g], kp[g], half_h, sincos);
        for (int i = 0; i < 6; ++i) sum[g].v[i] = sum[g].v[i] + two * kp[g].v[i];
      }
      for (int g = 0; g < kRegs; ++g) {
        kp[g] = Stage(k[g], x[g], f[g], t[g], kp[g], hh, sincos);
        for (int i = 0; i < 6; ++i) sum[g].v[i] = sum[g].v[i] + kp[g].v[i];
      }
      for (int g = 0; g < kRegs; ++g) {
        St next;
        for (int i = 0; i < 6; ++i) next.v[i] = x[g].v[i] + sixth_h * sum[g].v[i];
        t[g] = ShiftOrCompute(base[g], next.v[1] - x[g].v[1], next.v[2] - x[g].v[2], next.v[1],
                              next.v[2], sincos);
        x[g] = next;
      }
    }
    for (int g = 0; g < kRegs; ++g) {
      for (int i = 0; i < 6; ++i) x[g].v[i].Store(blk.x[i] + g * kWidth);
      t[g].s1.Store(blk.trig[kS1] + g * kWidth);
      t[g].c1.Store(blk.trig[kC1] + g * kWidth);
      t[g].s2.Store(blk.trig[kS2] + g * kWidth);
      t[g].c2.Store(blk.trig[kC2] + g * kWidth);
    }
  }
};

}  // namespace cpdip::lanes

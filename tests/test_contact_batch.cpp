// The contact law's two instantiations against each other, lane by lane: qg::update_contact on
// SIMD lanes (lanes::Pd, the MD force loop's kernel) and the scalar qg::update_contact (Vec3
// arguments, the static solver's and the tests'), for open, closing, touching, sliding and
// unloading pairs, with and without friction and damping. They share one text; this checks that
// the per-lane selections give the scalar results (to round-off) at every lane width.
#include "quasigran/md/contact_batch.hpp"

#include <gtest/gtest.h>

#include <random>

using namespace qg;
using namespace qg::md::simd;

namespace {

struct Case {
  Vec3 r, dv, wi, wj;
  double ri, rj, m_red;
  ContactHistory hist;
};

void expect_close(const Vec3& a, const Vec3& b, double scale, const char* what, int lane) {
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-12 * scale) << what << " lane " << lane << " c " << c;
}

void check(const HertzMindlin& law, bool friction, const std::vector<Case>& cases, double dt) {
  ASSERT_EQ(cases.size() % kLanes, 0u);
  for (std::size_t b = 0; b < cases.size(); b += kLanes) {
    BatchInput in{};
    BatchHistory hist{};
    Pd touching{}, sliding{};
    for (int k = 0; k < kLanes; ++k) {
      const Case& c = cases[b + k];
      in.r.x[k] = c.r.x(), in.r.y[k] = c.r.y(), in.r.z[k] = c.r.z();
      in.dv.x[k] = c.dv.x(), in.dv.y[k] = c.dv.y(), in.dv.z[k] = c.dv.z();
      in.wi.x[k] = c.wi.x(), in.wi.y[k] = c.wi.y(), in.wi.z[k] = c.wi.z();
      in.wj.x[k] = c.wj.x(), in.wj.y[k] = c.wj.y(), in.wj.z[k] = c.wj.z();
      in.ri[k] = c.ri, in.rj[k] = c.rj, in.r_eff[k] = c.ri * c.rj / (c.ri + c.rj), in.m_red[k] = c.m_red;
      hist.ft.x[k] = c.hist.ft.x(), hist.ft.y[k] = c.hist.ft.y(), hist.ft.z[k] = c.hist.ft.z();
      hist.n.x[k] = c.hist.n.x(), hist.n.y[k] = c.hist.n.y(), hist.n.z[k] = c.hist.n.z();
      hist.kt[k] = c.hist.kt;
      touching[k] = c.hist.touching, sliding[k] = c.hist.sliding;
    }
    hist.touching = mask_of(touching);
    hist.sliding = mask_of(sliding);
    const BatchResponse out = qg::update_contact(law, friction, in, dt, hist);
    for (int k = 0; k < kLanes; ++k) {
      const Case& c = cases[b + k];
      ContactHistory h = c.hist;
      const ContactResponse ref = update_contact(law, friction, c.r, c.ri, c.rj, c.dv, c.wi, c.wj, c.m_red, dt, h);
      const double fscale = std::max(1e-30, std::abs(ref.fn_el) + ref.f.norm());
      const Vec3 t(out.t.x[k], out.t.y[k], out.t.z[k]);
      expect_close(Vec3(out.f.x[k], out.f.y[k], out.f.z[k]), ref.f, fscale, "f", k);
      expect_close(-(c.ri - 0.5 * out.h[k]) * t, ref.torque_i, fscale * c.ri, "torque_i", k);
      expect_close(-(c.rj - 0.5 * out.h[k]) * t, ref.torque_j, fscale * c.rj, "torque_j", k);
      EXPECT_NEAR(out.h[k], ref.h, 1e-12 * c.ri);
      EXPECT_NEAR(out.fn_el[k], ref.fn_el, 1e-12 * fscale);
      EXPECT_NEAR(out.kn[k], ref.kn, 1e-12 * std::max(1.0, ref.kn));
      EXPECT_NEAR(out.fn_viscous[k], ref.fn_viscous, 1e-12 * fscale);
      expect_close(Vec3(hist.ft.x[k], hist.ft.y[k], hist.ft.z[k]), h.ft, fscale, "hist.ft", k);
      expect_close(Vec3(hist.n.x[k], hist.n.y[k], hist.n.z[k]), h.n, 1.0, "hist.n", k);
      EXPECT_NEAR(hist.kt[k], h.kt, 1e-12 * std::max(1.0, h.kt));
      EXPECT_EQ(hist.touching[k] != 0, h.touching) << "lane " << k;
      EXPECT_EQ(hist.sliding[k] != 0, h.sliding) << "lane " << k;
    }
  }
}

std::vector<Case> random_cases(std::size_t count, const HertzMindlin& law, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  const auto unit = [&] {
    Vec3 v(u(rng), u(rng), u(rng));
    return Vec3(v / v.norm());
  };
  std::vector<Case> out;
  for (std::size_t k = 0; k < count; ++k) {
    Case c;
    c.ri = 0.5e-3 * (0.8 + 0.4 * pos(rng));
    c.rj = 0.5e-3 * (0.8 + 0.4 * pos(rng));
    const int kind = static_cast<int>(k % 6);
    // deflection: 0 open and was touching, 1 open and apart, others closed
    const double h = kind == 0 ? -1e-6 : kind == 1 ? -1e-5 : 1e-7 * (0.1 + 10 * pos(rng));
    const Vec3 n = unit();
    c.r = (c.ri + c.rj - h) * n;
    c.dv = 1e-2 * Vec3(u(rng), u(rng), u(rng));
    c.wi = 20.0 * Vec3(u(rng), u(rng), u(rng));
    c.wj = 20.0 * Vec3(u(rng), u(rng), u(rng));
    c.m_red = 6e-7 * (0.5 + pos(rng));
    ContactHistory& hist = c.hist;
    hist.touching = kind != 1 && kind != 2;  // kind 2: a new contact
    if (hist.touching) {
      // previous normal a little off, previous stiffness above or below the current one
      Vec3 n_old = n + 1e-3 * Vec3(u(rng), u(rng), u(rng));
      hist.n = n_old / n_old.norm();
      const double r_eff = c.ri * c.rj / (c.ri + c.rj);
      const double kn = law.normal.stiffness(std::max(h, 1e-9), r_eff);
      hist.kt = law.tangential.stiffness(kn) * (kind == 4 ? 1.3 : 0.9);  // 4: unloading
      const double fn = law.normal.force(std::max(h, 1e-9), r_eff);
      Vec3 t = hist.n.cross(unit());
      t /= t.norm();
      hist.ft = (kind == 5 ? 1.2 : 0.5) * law.tangential.mu * fn * t;  // 5: pushed past the cap
      hist.sliding = kind == 5;
    }
    out.push_back(c);
  }
  return out;
}

TEST(ContactBatch, MatchesUpdateContact) {
  for (double mu : {0.3, 0.0})
    for (double zeta : {0.7, 0.0}) {
      Material mat;
      mat.mu = mu;
      mat.zeta = zeta;
      const auto law = HertzMindlin::from(mat);
      SCOPED_TRACE(testing::Message() << "mu " << mu << " zeta " << zeta);
      const auto cases = random_cases(48 * kLanes, law, 11);
      check(law, mu > 0, cases, 1e-7);
      check(law, mu > 0, cases, 0.0);
    }
}

}  // namespace

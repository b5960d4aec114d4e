// Tests of the TOML scene reader (io/scene.hpp) and of the readers that fill the jobs' settings
// from a scene (study/scene.hpp): typed values, lists, sections, and the errors that name the
// key, its line and the type expected.
#include "quasigran/core/types.hpp"
#include "quasigran/io/scene.hpp"
#include "quasigran/study/scene.hpp"

#include <gtest/gtest.h>

#include <string>

#include "error_of.hpp"

using namespace qg;
using qg::tests::error_of;

TEST(Scene, TypedValuesListsAndSections) {
  const Scene s = Scene::parse(R"(# a comment
title = "A and C at 100 kPa"   # strings may hold spaces
grains = 4_000
pressure = 100e3
mu = 0
plot = true
seeds = [1, 2, 5]
inertia = [1e-3, 1e-4]
zeta = 0.7
ncc = [false, true]
protocols = ["A", "C"]

[static]
q_max = 0.8
)", "t.toml");
  EXPECT_EQ(s.text("title", ""), "A and C at 100 kPa");
  EXPECT_EQ(s.integer("grains", 0), 4000);
  EXPECT_EQ(s.number("pressure", 0), 100e3);
  EXPECT_EQ(s.number("mu", 1), 0.0);  // an integer where a number is expected
  EXPECT_TRUE(s.flag("plot", false));
  EXPECT_EQ(s.integers("seeds", {}), (std::vector<long>{1, 2, 5}));
  EXPECT_EQ(s.numbers("inertia", {}), (std::vector<double>{1e-3, 1e-4}));
  EXPECT_EQ(s.numbers("zeta", {}), (std::vector<double>{0.7}));  // one value stands for a list of one
  EXPECT_EQ(s.flags("ncc", {}), (std::vector<bool>{false, true}));
  EXPECT_EQ(s.list("protocols", {}), (std::vector<std::string>{"A", "C"}));
  EXPECT_EQ(s.number("static.q_max", 0), 0.8);
  EXPECT_FALSE(s.has("q_max"));
  EXPECT_EQ(s.number("absent", 3.5), 3.5);
  EXPECT_EQ(s.list("absent", {"x"}), (std::vector<std::string>{"x"}));
  EXPECT_EQ(s.where("static.q_max"), "t.toml:14: 'static.q_max'");
}

TEST(Scene, WrongTypesNameKeyLineAndExpectedType) {
  const Scene s = Scene::parse("grains = \"fifty\"\nmax_steps = 2e6\nout = 3\nplot = \"yes\"\n"
                               "pressures = [1e4, \"abc\"]\nseeds = [1, 2.5]\n",
                               "w.toml");
  EXPECT_EQ(error_of([&] { s.integer("grains", 0); }),
            "w.toml:1: 'grains' must be an integer (e.g. 2000000 or 2_000_000), not the string 'fifty'");
  EXPECT_EQ(error_of([&] { s.number("grains", 0); }), "w.toml:1: 'grains' must be a number, not the string 'fifty'");
  EXPECT_EQ(error_of([&] { s.integer("max_steps", 0); }),
            "w.toml:2: 'max_steps' must be an integer (e.g. 2000000 or 2_000_000), not the float 2e+06");
  EXPECT_EQ(error_of([&] { s.text("out", ""); }), "w.toml:3: 'out' must be a string (in quotes), not the integer 3");
  EXPECT_EQ(error_of([&] { s.flag("plot", false); }), "w.toml:4: 'plot' must be true or false, not the string 'yes'");
  EXPECT_EQ(error_of([&] { s.numbers("pressures", {}); }),
            "w.toml:5: 'pressures' must be an array of numbers, not the string 'abc'");
  EXPECT_EQ(error_of([&] { s.integers("seeds", {}); }),
            "w.toml:6: 'seeds' must be an array of integers, not the float 2.5");
  EXPECT_EQ(error_of([&] { s.list("pressures", {}); }),
            "w.toml:5: 'pressures' must be an array of strings, not the float 10000");
}

TEST(Scene, UnknownKeysAreRefusedInFileOrder) {
  const Scene s = Scene::parse("job = \"x\"\nzzz = 1\naaa = 2\n[md]\nbogus = 1\n", "u.toml");
  EXPECT_EQ(error_of([&] { s.require_known({"job"}); }), "u.toml:2: unknown key 'zzz'");
  EXPECT_EQ(error_of([&] { s.require_known({"job", "zzz", "aaa"}); }), "u.toml:5: unknown key 'md.bogus'");
  EXPECT_EQ(error_of([&] { s.require_known({"job", "zzz", "aaa", "md.bogus"}); }), "");
}

TEST(Scene, OldFormatAndInvalidTomlAreRefusedWithTheirLine) {
  const std::string old = error_of([] { Scene::parse("# old\n\njob   compress  # c\ngrains 50\n", "old.scene"); });
  EXPECT_NE(old.find("old.scene:3: this is the old `key value` scene format; scenes are TOML now"), std::string::npos)
      << old;
  EXPECT_NE(old.find("scripts/scene_to_toml.py old.scene"), std::string::npos) << old;
  const std::string twice = error_of([] { Scene::parse("a = 1\nb = 2\na = 3\n", "d.toml"); });
  EXPECT_EQ(twice.rfind("d.toml:3: not valid TOML", 0), 0u) << twice;
  const std::string bad = error_of([] { Scene::parse("a = 1\nb = [1, 2\n", "b.toml"); });
  EXPECT_EQ(bad.rfind("b.toml:", 0), 0u) << bad;
  EXPECT_NE(bad.find("not valid TOML"), std::string::npos) << bad;
  EXPECT_EQ(error_of([] { Scene::read("/nonexistent/x.toml"); }), "cannot open scene file '/nonexistent/x.toml'");
}

TEST(SceneSettings, AbsentKeysKeepTheSettingsDefaults) {
  const auto c = study::compress_settings(Scene::parse("job = \"compress\"\n", "c.toml"));
  const study::SceneCompressSettings dc;
  EXPECT_EQ(c.grains, dc.grains);
  EXPECT_EQ(c.pressure, dc.pressure);
  EXPECT_EQ(c.max_steps, dc.max_steps);
  EXPECT_EQ(c.control_inertia, dc.control_inertia);
  EXPECT_EQ(c.out, dc.out);
  const auto v = study::static_vs_md_settings(Scene::parse("job = \"static_vs_md\"\n", "v.toml"));
  EXPECT_EQ(v.q_max, 0.8);
  EXPECT_EQ(v.dq, 0.05);
  EXPECT_EQ(v.inertia, 1e-5);
  EXPECT_EQ(v.state, "data/states/A-1-100000.state");
  const auto t = study::triax_study_settings(Scene::parse("job = \"triax\"\n", "t.toml"));
  EXPECT_EQ(t.ladder, (std::vector<double>{10e3, 31.6e3, 100e3, 316e3, 1e6}));
  EXPECT_EQ(t.grains, 4000u);
  EXPECT_EQ(t.prepare_max_steps, 3'000'000);
  EXPECT_EQ(t.control_bandwidth, 5.0);
  EXPECT_FALSE(t.plot_strain_max.has_value());
  EXPECT_EQ(t.scene, "t.toml");
}

TEST(SceneSettings, KeysFillTheSettings) {
  const auto v = study::static_vs_md_settings(Scene::parse(
      "job = \"static_vs_md\"\nout = \"o\"\n[static]\nq_max = 0.3\ndq = 0.1\n[md]\ninertia = 1e-4\nzeta = 0.5\n", "v"));
  EXPECT_EQ(v.q_max, 0.3);
  EXPECT_EQ(v.dq, 0.1);
  EXPECT_EQ(v.inertia, 1e-4);
  EXPECT_EQ(v.zeta, 0.5);
  EXPECT_EQ(v.out, "o");
  const auto t = study::triax_study_settings(Scene::parse(
      "job = \"triax\"\ntitle = \"two words\"\nprotocols = [\"A\", \"C\"]\nseeds = [1, 3]\nncc = [false, true]\n"
      "plot_rescaled = true\nplot_strain_max = 2e-3\nsize_distribution = \"uniform:0.7e-3:1.3e-3\"\n",
      "t"));
  EXPECT_EQ(t.title, "two words");
  EXPECT_EQ(t.protocols, (std::vector<char>{'A', 'C'}));
  EXPECT_EQ(t.seeds, (std::vector<std::uint64_t>{1, 3}));
  EXPECT_EQ(t.ncc, (std::vector<bool>{false, true}));
  EXPECT_TRUE(t.plot_rescaled);
  EXPECT_EQ(t.plot_strain_max.value_or(0), 2e-3);
  EXPECT_EQ(t.sizes.to_string(), "uniform:0.0007:0.0013");
}

TEST(SceneSettings, ValuesOutOfRangeAreRefused) {
  EXPECT_EQ(error_of([] { study::compress_settings(Scene::parse("grains = 1\n", "c")); }),
            "c:1: 'grains' must be at least 2");
  EXPECT_EQ(error_of([] { study::compress_settings(Scene::parse("grains = 5\nbogus = 1\n", "c")); }),
            "c:2: unknown key 'bogus'");
  EXPECT_EQ(error_of([] {
              study::compress_settings(Scene::parse("diameter = 1e-3\nsize_distribution = \"uniform:1e-3:2e-3\"\n", "c"));
            }),
            "c:2: 'size_distribution': give either 'diameter' or 'size_distribution'");
  EXPECT_EQ(error_of([] { study::triax_study_settings(Scene::parse("job = \"triax\"\nprotocols = [\"A\", \"B\"]\n", "t")); }),
            "t:2: 'protocols': unknown protocol 'B' (known: A, C)");
  EXPECT_EQ(error_of([] { study::triax_study_settings(Scene::parse("job = \"triax\"\nstate = \"/no/such.state\"\n", "t")); }),
            "t:2: 'state': no such state file '/no/such.state'");
  EXPECT_EQ(error_of([] { study::scene_job(Scene::parse("job = \"shear\"\n", "j")); }),
            "j: unknown job 'shear' (known: compress, triax, static_vs_md)");
  EXPECT_EQ(study::scene_job(Scene::parse("grains = 5\n", "j")), "compress");
}

// The episode-batch layout (nn/episode_batch.hpp): rows, mask, state offsets and last rows of a
// small hand-worked batch, the packing operations' values, and the errors (their gradients:
// gradcheck_test).
#include <gtest/gtest.h>

#include <vector>

#include "prefmarl/core/error.hpp"
#include "prefmarl/nn/episode_batch.hpp"
#include "prefmarl/nn/modules.hpp"
#include "prefmarl/nn/ops.hpp"
#include "test_util.hpp"

namespace prefmarl::nn {
namespace {

using testing::GradientsOk;
using testing::Random;
using Leaves = std::span<const Var>;

// Two agents. Episode 0: 3 steps, agent 1 acts on step 0 only. Episode 1: 2 steps, agent 1 never
// acts. Packed: T = 3, 4 sequences, 12 rows (t, b, i) = 4t + 2b + i.
const std::vector<int8_t> kEpisode0{0, 1, 2, -1, 1, -1}, kEpisode1{1, -1, 0, -1};

void Lay(EpisodeBatch& layout) {
  layout.Begin(2);
  layout.Add(3, kEpisode0);
  layout.Add(2, kEpisode1);
  layout.Finish();
}

TEST(EpisodeBatch, RowsMaskOffsetsAndLastRows) {
  EpisodeBatch layout;
  Lay(layout);
  EXPECT_EQ(layout.Episodes(), 2);
  EXPECT_EQ(layout.Steps(), 3);
  EXPECT_EQ(layout.Sequences(), 4);
  EXPECT_EQ(layout.Rows(), 12);
  EXPECT_EQ(layout.Row(2, 1, 1), 11);
  const std::vector<float> mask(layout.MaskValues().begin(), layout.MaskValues().end());
  EXPECT_EQ(mask, (std::vector<float>{1, 1, 1, 0, 1, 0, 1, 0, 1, 0, 0, 0}));
  // States: episode 0 has rows 0-3 of the concatenation, episode 1 rows 4-6.
  EXPECT_EQ(layout.StateRow(0, 3), 3);
  EXPECT_EQ(layout.StateRow(1, 0), 4);
  EXPECT_EQ(layout.States(), 7);
  const std::vector<int32_t> state_index(layout.StateIndex().begin(), layout.StateIndex().end());
  EXPECT_EQ(state_index, (std::vector<int32_t>{0, 1, 8, -1, 2, -1, 10, -1, 4, -1, -1, -1}));
  // Agent 1 of episode 1 never acted: its row at the last step.
  const std::vector<int32_t> last(layout.LastRowIndex().begin(), layout.LastRowIndex().end());
  EXPECT_EQ(last, (std::vector<int32_t>{8, 1, 6, 11}));
  std::vector<int> seen(12, -1);
  layout.ForEachValidRow(1.0, [&](int64_t row, int b, int t, int i, int action) {
    EXPECT_EQ(row, layout.Row(t, b, i));
    seen[row] = action;
  });
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 1, -1, 2, -1, 0, -1, 1, -1, -1, -1}));
  // A second layout in the same object forgets the first.
  layout.Begin(2);
  layout.Add(1, std::span<const int8_t>(kEpisode1).first(2));
  layout.Finish();
  EXPECT_EQ(layout.Rows(), 2);
  EXPECT_EQ(layout.States(), 2);
}

TEST(EpisodeBatch, PackStatesAndLastRowsValues) {
  EpisodeBatch layout;
  Lay(layout);
  Tape t(Tape::Mode::kInference);
  Matrix states(14, 1);  // state s, agent i at row 2s + i; value 10 s + i
  for (int s = 0; s < 7; ++s) {
    for (int i = 0; i < 2; ++i) states(2 * s + i, 0) = static_cast<float>(10 * s + i);
  }
  const Var in = t.Constant(states);
  Matrix before(12, 1), after(12, 1);
  before << 0, 1, 40, 0, 10, 0, 50, 0, 20, 0, 0, 0;
  after << 10, 11, 50, 0, 20, 0, 60, 0, 30, 0, 0, 0;
  EXPECT_EQ(Matrix(t.Value(PackStates(in, layout, 0))), before);
  EXPECT_EQ(Matrix(t.Value(PackStates(in, layout, 1))), after);
  Matrix sequence(12, 1);
  for (int r = 0; r < 12; ++r) sequence(r, 0) = static_cast<float>(r);
  Matrix last(4, 1);
  last << 8, 1, 6, 11;
  EXPECT_EQ(Matrix(t.Value(LastRows(t.Constant(sequence), layout))), last);
}

TEST(EpisodeBatch, MaxOverStepsReadsOnlyValidRows) {
  EpisodeBatch layout;
  Lay(layout);
  Tape t(Tape::Mode::kInference);
  // Column 0 rises with the row, column 1 falls: the maxima lie at each sequence's last and first
  // valid rows. The invalid rows hold values above every valid one, and must not count.
  Matrix sequence(12, 2);
  for (int r = 0; r < 12; ++r) {
    sequence(r, 0) = static_cast<float>(r);
    sequence(r, 1) = static_cast<float>(-r);
  }
  for (int r : {3, 5, 7, 9, 10, 11}) sequence.row(r).setConstant(100.0f);
  // Valid rows: sequence 0 (episode 0, agent 0): 0, 4, 8; sequence 1: 1; sequence 2: 2, 6;
  // sequence 3 (episode 1, agent 1) none.
  Matrix expected(4, 2);
  expected << 8, 0, 1, -1, 6, -2, 0, 0;
  EXPECT_EQ(Matrix(t.Value(MaxOverSteps(t.Constant(sequence), layout))), expected);
}

TEST(EpisodeBatch, LastRowsOfARecurrentSequenceAreItsFinalStates) {
  // Masked steps keep the state, so each sequence's last valid row equals its row at step T - 1.
  EpisodeBatch layout;
  Lay(layout);
  Gru gru(3, 4);
  Rng rng(2);
  gru.Init(rng);
  Tape t(Tape::Mode::kInference);
  const Matrix x = Random("x", 12, 3, 3).value, h0 = Random("h0", 4, 4, 4).value;
  const Var h = gru.Sequence(t, t.Constant(x), t.Constant(h0), layout.Mask(t), layout.Steps());
  EXPECT_EQ(Matrix(t.Value(LastRows(h, layout))), Matrix(t.Value(SliceRows(h, 8, 4))));
  EXPECT_EQ(Matrix(t.Value(LastRows(h, layout)).row(3)), Matrix(h0.row(3)));  // never acted
}

TEST(EpisodeBatch, BadShapesNameTheOperation) {
  EpisodeBatch layout;
  layout.Begin(2);
  try {
    layout.Add(3, std::span<const int8_t>(kEpisode0).first(5));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(),
                 "nn::EpisodeBatch: episode 0 of length 3 has 5 actions, expected length x 2 agents with length >= 1");
  }
  EXPECT_THROW(layout.Finish(), Error);  // no episodes
  Lay(layout);
  Tape t;
  const Matrix states = Matrix::Zero(13, 2);
  try {
    PackStates(t.Constant(states), layout, 0);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "nn::PackStates: states 13 x 2 must have States() x agents = 14 rows");
  }
  EXPECT_THROW(PackStates(t.Constant(Matrix::Zero(14, 2)), layout, 2), Error);
  EXPECT_THROW(LastRows(t.Constant(states), layout), Error);
  EXPECT_THROW(MaxOverSteps(t.Constant(states), layout), Error);
}

}  // namespace
}  // namespace prefmarl::nn

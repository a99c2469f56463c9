#include "prefmarl/nn/recurrent.hpp"

#include "kernels.hpp"
#include "prefmarl/nn/bf16.hpp"

namespace prefmarl::nn {

using internal::ConstMap;
using internal::ShapeError;
using internal::ShapeText;
using internal::ValueOf;

namespace {

// Node inputs of both recurrent ops.
enum Input { kX = 0, kState0, kWih, kWhh, kBih, kBhh, kMask };

struct Dims {
  int64_t batch, hidden, steps, input, rows;
};

// A weight's shape, from a Var or a packed copy (text only for an error message).
struct WeightShape {
  bool valid;
  int64_t rows, cols;
  std::string Text() const { return std::to_string(rows) + " x " + std::to_string(cols); }
};
WeightShape ShapeOf(Var w) { return {w.Valid(), w.Valid() ? w.rows() : 0, w.Valid() ? w.cols() : 0}; }
WeightShape ShapeOf(const Bf16Weight& w) { return {true, w.Rows(), w.Cols()}; }

Dims CheckShapes(const char* op, Var x, Var state0, int state_width, int gates, const WeightShape& w_ih,
                 const WeightShape& w_hh, Var b_ih, Var b_hh, Var mask, int steps) {
  if (steps < 1) ShapeError(op, "steps must be >= 1, got " + std::to_string(steps));
  if (state0.cols() % state_width != 0) {
    ShapeError(op, "state0 " + ShapeText(state0) + " must have " + std::to_string(state_width) + " x hidden columns");
  }
  const Dims d{state0.rows(), state0.cols() / state_width, steps, x.cols(), static_cast<int64_t>(steps) * state0.rows()};
  if (x.rows() != d.rows) {
    ShapeError(op, "x " + ShapeText(x) + " must have steps x batch = " + std::to_string(d.rows) + " rows");
  }
  const auto expect = [&](const char* name, Var v, int64_t rows, int64_t cols) {
    if (!v.Valid() || v.rows() != rows || v.cols() != cols) {
      ShapeError(op, std::string(name) + " must be " + std::to_string(rows) + " x " + std::to_string(cols) + ", got " +
                         (v.Valid() ? ShapeText(v) : std::string("none")));
    }
  };
  const auto expect_weight = [&](const char* name, const WeightShape& w, int64_t rows, int64_t cols) {
    if (!w.valid || w.rows != rows || w.cols != cols) {
      ShapeError(op, std::string(name) + " must be " + std::to_string(rows) + " x " + std::to_string(cols) + ", got " +
                         (w.valid ? w.Text() : std::string("none")));
    }
  };
  expect_weight("w_ih", w_ih, gates * d.hidden, d.input);
  expect_weight("w_hh", w_hh, gates * d.hidden, d.hidden);
  expect("b_ih", b_ih, 1, gates * d.hidden);
  expect("b_hh", b_hh, 1, gates * d.hidden);
  if (mask.Valid()) expect("mask", mask, d.rows, 1);
  return d;
}

Dims DimsOf(const Node& n) { return {n.int_attr[0], n.int_attr[1], n.int_attr[2], n.int_attr[3], n.int_attr[0] * n.int_attr[2]}; }

// Kept in the node so that the backward pass splits the rows as the forward pass did.
void StoreDims(Node& n, const Dims& d, int chunks) { n.int_attr = {d.batch, d.hidden, d.steps, d.input, chunks, 0}; }

// Rows of the mask for one step of one chunk, or nullptr without a mask.
const float* MaskRows(Tape& t, const Node& n, int64_t row) {
  const int32_t m = n.inputs[kMask];
  return m >= 0 ? t.GetNode(m).value + row : nullptr;
}

using Column = Eigen::Map<const Eigen::ArrayXf>;

// Runs body(chunk, first_row, count) over the split of the batch rows into `chunks` ranges, one
// per thread; each range runs its whole recurrence.
template <typename Body>
void ForEachBatchChunk(int64_t batch, int chunks, const Body& body) {
  ParallelChunks(chunks, [&](int c) {
    const auto [b0, b1] = internal::ChunkRange(batch, chunks, c);
    if (b1 > b0) body(c, b0, b1 - b0);
  });
}

// What the backward passes of both cells read from their node.
struct BackwardContext {
  BackwardContext(Tape& t, int32_t id)
      : n(t.GetNode(id)),
        d(DimsOf(n)),
        chunks(static_cast<int>(n.int_attr[4])),
        chunk_rows((d.batch + chunks - 1) / chunks),
        aux(n.aux.data()),
        out(ValueOf(t, id)),
        dy(ConstMap(t.GradOf(id))),
        state0(ValueOf(t, n.inputs[kState0])),
        w_hh(ValueOf(t, n.inputs[kWhh])),
        state0_id(n.inputs[kState0]),
        state0_grad(t.NeedsGrad(state0_id)),
        state0_accumulate(state0_grad && internal::TakeGrad(t, state0_id)) {}
  Node& n;
  const Dims d;
  const int chunks;
  const int64_t chunk_rows;
  float* aux;
  const ConstMatrixMap out, dy, state0, w_hh;
  const int32_t state0_id;
  const bool state0_grad, state0_accumulate;
};

// ---- GRU ----
// aux: gi (rows x 3H: input projections, then their gradients) | saved (rows x 4H: r, z, n and
// the recurrent n-projection) | dghn (rows x H, training only: gradient of that projection; the
// r and z parts equal those of the input projections) | per-chunk scratch (5H per row).

void GruBackward(Tape& t, int32_t id) {
  const BackwardContext ctx(t, id);
  Node& n = ctx.n;
  const Dims& d = ctx.d;
  const int64_t h = d.hidden, b = d.batch, rows = d.rows, chunk_rows = ctx.chunk_rows;
  MatrixMap dgi(ctx.aux, rows, 3 * h);
  const MatrixMap saved(ctx.aux + rows * 3 * h, rows, 4 * h);
  MatrixMap dghn(ctx.aux + rows * 7 * h, rows, h);
  float* scratch = ctx.aux + rows * 8 * h;
  const ConstMatrixMap &out = ctx.out, &dy = ctx.dy, &h0 = ctx.state0, &w_hh = ctx.w_hh;
  ForEachBatchChunk(b, ctx.chunks, [&](int c, int64_t b0, int64_t cnt) {
    float* base = scratch + c * chunk_rows * 5 * h;
    MatrixMap dh(base, cnt, h), dnew(base + chunk_rows * h, cnt, h), gh(base + 2 * chunk_rows * h, cnt, 3 * h);
    dh.setZero();
    for (int64_t step = d.steps - 1; step >= 0; --step) {
      const int64_t row = step * b + b0;
      dh += dy.middleRows(row, cnt);
      const ConstMatrixMap hp(step == 0 ? h0.data() + b0 * h : out.data() + (row - b) * h, cnt, h);
      const auto s = saved.middleRows(row, cnt);
      const auto r = s.leftCols(h).array(), z = s.middleCols(h, h).array(), nn = s.middleCols(2 * h, h).array(),
                 ghn = s.rightCols(h).array();
      if (const float* m = MaskRows(t, n, row)) {
        dnew.array() = dh.array().colwise() * Column(m, cnt);
      } else {
        dnew = dh;
      }
      auto gi = dgi.middleRows(row, cnt);
      gi.rightCols(h).array() = dnew.array() * (1.0f - z) * (1.0f - nn.square());
      gi.leftCols(h).array() = gi.rightCols(h).array() * ghn * r * (1.0f - r);
      gi.middleCols(h, h).array() = dnew.array() * (hp.array() - nn) * z * (1.0f - z);
      gh.leftCols(2 * h) = gi.leftCols(2 * h);
      gh.rightCols(h).array() = gi.rightCols(h).array() * r;
      dghn.middleRows(row, cnt) = gh.rightCols(h);
      dh.array() -= dnew.array() * (1.0f - z);
      internal::SerialAB(gh, w_hh, dh, true);
    }
    if (ctx.state0_grad) {
      auto g = t.GradOf(ctx.state0_id).middleRows(b0, cnt);
      if (ctx.state0_accumulate) {
        g += dh;
      } else {
        g = dh;
      }
    }
  });
  Buffer& partials = n.scratch;
  internal::WeightGrads(t, dgi, ValueOf(t, n.inputs[kX]), n.inputs[kWih], n.inputs[kBih], partials);
  // Recurrent weights: the previous states are h0 for step 0 and the outputs shifted by one step;
  // the r and z blocks take the input projections' gradients, the n block dghn.
  const int32_t w_hh_id = n.inputs[kWhh], b_hh_id = n.inputs[kBhh];
  if (t.NeedsGrad(w_hh_id) || t.NeedsGrad(b_hh_id)) {
    MatrixMap dw = t.NeedsGrad(w_hh_id) ? t.GradZeroed(w_hh_id) : MatrixMap(nullptr, 0, 0);
    float* db = t.NeedsGrad(b_hh_id) ? t.GradZeroed(b_hh_id).data() : nullptr;
    for (const bool first : {true, false}) {
      if (!first && d.steps == 1) break;
      const int64_t begin = first ? 0 : b, count = first ? b : rows - b;
      const internal::ConstRef prev = first ? internal::ConstRef(h0) : internal::ConstRef(out.topRows(rows - b));
      const auto rz = dgi.middleRows(begin, count).leftCols(2 * h);
      const auto hn = dghn.middleRows(begin, count);
      if (dw.size() > 0) {
        internal::AccumulateAtB(rz, prev, dw.topRows(2 * h), db, partials);
        internal::AccumulateAtB(hn, prev, dw.bottomRows(h), db ? db + 2 * h : nullptr, partials);
      } else {
        Eigen::Map<Eigen::RowVectorXf>(db, 2 * h) += rz.colwise().sum();
        Eigen::Map<Eigen::RowVectorXf>(db + 2 * h, h) += hn.colwise().sum();
      }
    }
  }
  const int32_t x_id = n.inputs[kX];
  if (t.NeedsGrad(x_id)) {
    internal::ProductAB(dgi, ValueOf(t, n.inputs[kWih]), t.GradOf(x_id), internal::TakeGrad(t, x_id));
  }
}

// ---- LSTM ----
// aux: ga (rows x 4H: pre-activations, then activations i, f, g, o, then their gradients) |
// per-chunk scratch.

void LstmBackward(Tape& t, int32_t id) {
  const BackwardContext ctx(t, id);
  Node& n = ctx.n;
  const Dims& d = ctx.d;
  const int64_t h = d.hidden, b = d.batch, rows = d.rows, chunk_rows = ctx.chunk_rows;
  MatrixMap ga(ctx.aux, rows, 4 * h);
  float* scratch = ctx.aux + rows * 4 * h;
  const ConstMatrixMap &out = ctx.out, &dy = ctx.dy, &s0 = ctx.state0, &w_hh = ctx.w_hh;
  ForEachBatchChunk(b, ctx.chunks, [&](int c, int64_t b0, int64_t cnt) {
    float* base = scratch + c * chunk_rows * 5 * h;
    MatrixMap dh(base, cnt, h), dc(base + chunk_rows * h, cnt, h), dhn(base + 2 * chunk_rows * h, cnt, h),
        dcn(base + 3 * chunk_rows * h, cnt, h), tmp(base + 4 * chunk_rows * h, cnt, h);
    dh.setZero();
    dc.setZero();
    for (int64_t step = d.steps - 1; step >= 0; --step) {
      const int64_t row = step * b + b0;
      dh += dy.middleRows(row, cnt).leftCols(h);
      dc += dy.middleRows(row, cnt).rightCols(h);
      const ConstMatrixMap prev(step == 0 ? s0.data() + b0 * 2 * h : out.data() + (row - b) * 2 * h, cnt, 2 * h);
      const auto cp = prev.rightCols(h).array();
      auto a = ga.middleRows(row, cnt);
      auto i = a.leftCols(h).array(), f = a.middleCols(h, h).array(), g = a.middleCols(2 * h, h).array(),
           o = a.rightCols(h).array();
      const auto tc = out.middleRows(row, cnt).rightCols(h).array().tanh();
      const float* m = MaskRows(t, n, row);
      if (m) {
        dhn.array() = dh.array().colwise() * Column(m, cnt);
        dcn.array() = dc.array().colwise() * Column(m, cnt);
        dc -= dcn;
        dh -= dhn;
      } else {
        dhn = dh;
        dcn = dc;
        dc.setZero();
        dh.setZero();
      }
      dcn.array() += dhn.array() * o * (1.0f - tc.square());
      dc.array() += dcn.array() * f;
      tmp.array() = dcn.array() * g * i * (1.0f - i);
      g = dcn.array() * i * (1.0f - g.square());
      i = tmp.array();
      f = dcn.array() * cp * f * (1.0f - f);
      o = dhn.array() * tc * o * (1.0f - o);
      internal::SerialAB(a, w_hh, dh, true);
    }
    if (ctx.state0_grad) {
      auto g = t.GradOf(ctx.state0_id).middleRows(b0, cnt);
      if (ctx.state0_accumulate) {
        g.leftCols(h) += dh;
        g.rightCols(h) += dc;
      } else {
        g.leftCols(h) = dh;
        g.rightCols(h) = dc;
      }
    }
  });
  Buffer& partials = n.scratch;
  internal::WeightGrads(t, ga, ValueOf(t, n.inputs[kX]), n.inputs[kWih], n.inputs[kBih], partials);
  internal::WeightGrads(t, ga.topRows(b), s0.leftCols(h), n.inputs[kWhh], n.inputs[kBhh], partials);
  if (d.steps > 1) {
    internal::WeightGrads(t, ga.bottomRows(rows - b), out.topRows(rows - b).leftCols(h), n.inputs[kWhh],
                          n.inputs[kBhh], partials);
  }
  const int32_t x_id = n.inputs[kX];
  if (t.NeedsGrad(x_id)) {
    internal::ProductAB(ga, ValueOf(t, n.inputs[kWih]), t.GradOf(x_id), internal::TakeGrad(t, x_id));
  }
}

// GruSequence's forward pass with its products given: input(gi) sets gi = x w_ih^T for every row,
// recurrent(hp, gh) sets gh = hp w_hh^T for one chunk's rows (on that chunk's thread).
template <typename InputProduct, typename RecurrentProduct>
Var GruForward(const Dims& d, Var x, Var h0, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask, const InputProduct& input,
               const RecurrentProduct& recurrent) {
  Tape& t = *x.tape;
  const int64_t h = d.hidden, b = d.batch, rows = d.rows;
  const int chunks = internal::RowChunks(b, 6.0 * h * h * d.steps);
  const int64_t chunk_rows = (b + chunks - 1) / chunks;
  const Var out = t.NewNode(static_cast<int>(rows), static_cast<int>(h), &GruBackward, {x, h0, w_ih, w_hh, b_ih, b_hh, mask});
  Node& n = t.GetNode(out);
  StoreDims(n, d, chunks);
  const bool train = n.needs_grad;
  float* aux = t.Aux(out, static_cast<std::size_t>(rows * (train ? 8 : 7) * h + chunks * chunk_rows * 5 * h));
  MatrixMap gi(aux, rows, 3 * h), saved(aux + rows * 3 * h, rows, 4 * h);
  float* scratch = aux + rows * (train ? 8 : 7) * h;
  const ConstMatrixMap h0v = ValueOf(t, h0.id), b_hh_v = ValueOf(t, b_hh.id);
  MatrixMap y = t.Value(out);
  input(gi);
  gi.rowwise() += ValueOf(t, b_ih.id).row(0);
  ForEachBatchChunk(b, chunks, [&](int c, int64_t b0, int64_t cnt) {
    MatrixMap gh(scratch + c * chunk_rows * 5 * h, cnt, 3 * h);
    for (int64_t step = 0; step < d.steps; ++step) {
      const int64_t row = step * b + b0;
      const ConstMatrixMap hp(step == 0 ? h0v.data() + b0 * h : y.data() + (row - b) * h, cnt, h);
      recurrent(hp, gh);
      gh.rowwise() += b_hh_v.row(0);
      const auto g = gi.middleRows(row, cnt);
      auto s = saved.middleRows(row, cnt);
      s.leftCols(h) = (g.leftCols(h) + gh.leftCols(h)).array().logistic().matrix();
      s.middleCols(h, h) = (g.middleCols(h, h) + gh.middleCols(h, h)).array().logistic().matrix();
      s.rightCols(h) = gh.rightCols(h);
      s.middleCols(2 * h, h) = (g.rightCols(h).array() + s.leftCols(h).array() * gh.rightCols(h).array()).tanh().matrix();
      const auto z = s.middleCols(h, h).array(), nn = s.middleCols(2 * h, h).array();
      auto hn = y.middleRows(row, cnt).array();
      hn = nn + z * (hp.array() - nn);
      if (const float* m = MaskRows(t, t.GetNode(out), row)) {
        hn = hp.array() + (hn - hp.array()).colwise() * Column(m, cnt);
      }
    }
  });
  return out;
}

}  // namespace

Var GruSequence(Var x, Var h0, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask, int steps) {
  const Dims d = CheckShapes("GruSequence", x, h0, 1, 3, ShapeOf(w_ih), ShapeOf(w_hh), b_ih, b_hh, mask, steps);
  Tape& t = *x.tape;
  const ConstMatrixMap w_hh_v = ValueOf(t, w_hh.id);
  return GruForward(
      d, x, h0, w_ih, w_hh, b_ih, b_hh, mask,
      [&](MatrixMap& gi) { internal::ProductABt(ValueOf(t, x.id), ValueOf(t, w_ih.id), gi, false); },
      [&](const ConstMatrixMap& hp, MatrixMap& gh) { internal::SerialABt(hp, w_hh_v, gh, false); });
}

Var GruSequenceBf16(Var x, Var h0, const Bf16Weight& w_ih, const Bf16Weight& w_hh, Var b_ih, Var b_hh, Var mask,
                    int steps) {
  const Dims d = CheckShapes("GruSequenceBf16", x, h0, 1, 3, ShapeOf(w_ih), ShapeOf(w_hh), b_ih, b_hh, mask, steps);
  internal::RequireBf16Inference("GruSequenceBf16", *x.tape);
  Tape& t = *x.tape;
  return GruForward(
      d, x, h0, Var{}, Var{}, b_ih, b_hh, mask,
      [&](MatrixMap& gi) { internal::Bf16ProductABt(ValueOf(t, x.id), w_ih, gi, nullptr, true, nullptr); },
      [&](const ConstMatrixMap& hp, MatrixMap& gh) {
        internal::Bf16ProductABt(hp, w_hh, gh, nullptr, false, nullptr);
      });
}

Var LstmSequence(Var x, Var state0, Var w_ih, Var w_hh, Var b_ih, Var b_hh, Var mask, int steps) {
  const Dims d =
      CheckShapes("LstmSequence", x, state0, 2, 4, ShapeOf(w_ih), ShapeOf(w_hh), b_ih, b_hh, mask, steps);
  Tape& t = *x.tape;
  const int64_t h = d.hidden, b = d.batch, rows = d.rows;
  const int chunks = internal::RowChunks(b, 8.0 * h * h * d.steps);
  const int64_t chunk_rows = (b + chunks - 1) / chunks;
  const Var out =
      t.NewNode(static_cast<int>(rows), static_cast<int>(2 * h), &LstmBackward, {x, state0, w_ih, w_hh, b_ih, b_hh, mask});
  Node& n = t.GetNode(out);
  StoreDims(n, d, chunks);
  float* aux = t.Aux(out, static_cast<std::size_t>(rows * 4 * h + chunks * chunk_rows * 5 * h));
  MatrixMap ga(aux, rows, 4 * h);
  const ConstMatrixMap s0 = ValueOf(t, state0.id), w_hh_v = ValueOf(t, w_hh.id), b_hh_v = ValueOf(t, b_hh.id);
  MatrixMap y = t.Value(out);
  internal::ProductABt(ValueOf(t, x.id), ValueOf(t, w_ih.id), ga, false);
  // Two broadcasts: broadcasting the sum of the biases would evaluate it into a heap temporary.
  ga.rowwise() += ValueOf(t, b_ih.id).row(0);
  ga.rowwise() += b_hh_v.row(0);
  ForEachBatchChunk(b, chunks, [&](int, int64_t b0, int64_t cnt) {
    for (int64_t step = 0; step < d.steps; ++step) {
      const int64_t row = step * b + b0;
      const ConstMatrixMap prev(step == 0 ? s0.data() + b0 * 2 * h : y.data() + (row - b) * 2 * h, cnt, 2 * h);
      auto a = ga.middleRows(row, cnt);
      internal::SerialABt(prev.leftCols(h), w_hh_v, a, true);
      a.leftCols(2 * h) = a.leftCols(2 * h).array().logistic().matrix();
      a.middleCols(2 * h, h) = a.middleCols(2 * h, h).array().tanh().matrix();
      a.rightCols(h) = a.rightCols(h).array().logistic().matrix();
      const auto i = a.leftCols(h).array(), f = a.middleCols(h, h).array(), g = a.middleCols(2 * h, h).array(),
                 o = a.rightCols(h).array();
      auto next = y.middleRows(row, cnt);
      auto hn = next.leftCols(h).array();
      auto cn = next.rightCols(h).array();
      cn = f * prev.rightCols(h).array() + i * g;
      hn = o * cn.tanh();
      if (const float* m = MaskRows(t, t.GetNode(out), row)) {
        cn = prev.rightCols(h).array() + (cn - prev.rightCols(h).array()).colwise() * Column(m, cnt);
        hn = prev.leftCols(h).array() + (hn - prev.leftCols(h).array()).colwise() * Column(m, cnt);
      }
    }
  });
  return out;
}

}  // namespace prefmarl::nn

#include "spu_sim/kernel_costs.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "spu_sim/local_store.h"

namespace aof::spu {
namespace {

using Counted = Unrolled<CountingMachine, kUnroll>;

// A tile of 2 rows by 3 iterations with a 2 x 2 x 2 field covering it: the loops' timing
// does not depend on the values, only on the loop counts.
class CalibrationTile {
public:
    static constexpr std::uint32_t kRows = 2 * kUnroll, kIterations = 3;

    CalibrationTile() : ls_(LocalStoreConfig{kDefaultLocalStoreBytes, 0}) {
        view_.rows = kRows;
        view_.iterations = kIterations;
        view_.inputStride = kIterations * kIterationBytes;
        view_.idStride = kIterations * kIterationClassBytes + 16;
        view_.aoQuadwords = kIterations;
        view_.aoStride = kIterations * 16;
        view_.accStride = std::max(kAccLeadBytes + kIterations * kIterationBytes, (4 * kIterations + 3) * 16);
        view_.rayScaleX = 0.01f;
        view_.rayBiasX = -0.5f;
        view_.rayScaleY = -0.01f;
        view_.rayBiasY = 0.5f;
        const LsBuffer depth = ls_.allocate("depth", kRows * view_.inputStride, 128);
        for (float& d : ls_.span<float>(depth)) d = 1.0f;
        view_.depth = ls_.span<const std::byte>(depth);
        const LsBuffer background = ls_.allocate("background", kRows * view_.inputStride, 128);
        for (float& d : ls_.span<float>(background)) d = std::numeric_limits<float>::infinity();
        background_ = ls_.span<const std::byte>(background);
        view_.normal = ls_.span<const std::byte>(ls_.allocate("normals", kRows * view_.inputStride, 128));
        view_.ids = ls_.span<const std::byte>(ls_.allocate("classes", kRows * view_.idStride, 128));
        view_.acc = ls_.span<std::byte>(ls_.allocate("acc", kRows * view_.accStride, 128));
        view_.ao = ls_.span<std::byte>(ls_.allocate("ao", kRows * view_.aoStride, 128));

        FieldEvalRecord f{};
        for (int r = 0; r < 3; ++r) {
            f.objectFromCamera[r][r] = 1.0f;
            f.boxMin[r] = -1e6f;
            f.boxMax[r] = 1e6f;
            f.gridScale[r] = 1.0f;
            f.gridMax[r] = 1.0f;
            f.normalToVoxel[r][r] = 1.0f;
            f.axisToWorld[r][r] = 1.0f;
            f.res[r] = 2;
        }
        f.rowPitch = 16;
        f.slicePitch = 32;
        f.textureBytes = 64;
        const LsBuffer record = ls_.allocate("record", sizeof f, 128);
        std::memcpy(ls_.span<std::byte>(record).data(), &f, sizeof f);
        record_ = ls_.span<const std::byte>(record);
        texture_ = ls_.span<const std::byte>(ls_.allocate("texture", f.textureBytes, 128));
        window_.y1 = window_.ownY1 = window_.z1 = window_.ownZ1 = 1;
        window_.sliceBytes = f.slicePitch;

        FieldCullRecord hit{}, miss{};
        for (int c = 0; c < 8; ++c) {
            hit.cornerX[c] = (c & 1) ? 1.0f : -1.0f;
            hit.cornerY[c] = (c & 2) ? 1.0f : -1.0f;
            hit.cornerZ[c] = (c & 4) ? -2.0f : -4.0f;
            miss.cornerX[c] = hit.cornerX[c] + 100.0f;
            miss.cornerY[c] = hit.cornerY[c];
            miss.cornerZ[c] = hit.cornerZ[c];
        }
        const LsBuffer cull = ls_.allocate("cull", 2 * sizeof(FieldCullRecord), 128);
        std::memcpy(ls_.span<std::byte>(cull).data(), &hit, sizeof hit);
        std::memcpy(ls_.span<std::byte>(cull).data() + sizeof hit, &miss, sizeof miss);
        hitRecord_ = ls_.span<const std::byte>(cull).first(sizeof hit);
        missRecord_ = ls_.span<const std::byte>(cull).subspan(sizeof hit);
        frustum_ = {-0.5f, 0.5f, -0.5f, 0.5f, 2.5f, 3.5f};
        blockBounds_ = ls_.span<std::byte>(ls_.allocate("block bounds", 16 * kIterations, 128));
        frustumInputs_.bounds = ls_.span<const std::byte>(ls_.allocate("one block's bounds", 16, 16));
        frustumInputs_.x0 = 16;
        frustumInputs_.x1 = 31;
        frustumInputs_.y0 = 8;
        frustumInputs_.y1 = 15;
        frustumInputs_.rayScaleX = view_.rayScaleX;
        frustumInputs_.rayBiasX = view_.rayBiasX;
        frustumInputs_.rayScaleY = view_.rayScaleY;
        frustumInputs_.rayBiasY = view_.rayBiasY;
    }

    TileView view(std::uint32_t rows, std::uint32_t iterations, bool receivers = true) const {
        TileView v = view_;
        if (!receivers) v.depth = background_;
        v.rows = rows;
        v.iterations = iterations;
        v.aoQuadwords = iterations;
        return v;
    }
    PassRange range(std::uint32_t rows, std::uint32_t iterations) const { return {0, rows, 0, iterations}; }

    LocalStore ls_;
    TileView view_;
    std::span<const std::byte> background_, record_, texture_, hitRecord_, missRecord_;
    std::span<std::byte> blockBounds_;
    BlockFrustumInputs frustumInputs_;
    TextureWindow window_;
    TileFrustum frustum_;
};

template <class Run>
std::uint64_t cyclesOf(const SimdTimingTable& timing, Run&& run) {
    CountingMachine counting(timing);
    Counted m(counting);
    run(m);
    return counting.counts().drainedCycles;
}

// c(rows, iterations) = fixed + rows * (perRow + iterations * perIteration), from three runs.
template <class Run>
LoopCost fit(const SimdTimingTable& timing, Run&& run) {
    const auto c = [&](std::uint32_t rows, std::uint32_t iterations) {
        return static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) { run(m, rows, iterations); }));
    };
    const std::int64_t c12 = c(1, 2), c13 = c(1, 3), c23 = c(2, 3);
    LoopCost cost;
    cost.perIteration = c13 - c12;
    cost.perRow = c23 - c13 - 3 * cost.perIteration;
    cost.fixed = c13 - cost.perRow - 3 * cost.perIteration;
    return cost;
}

}  // namespace

KernelCosts KernelCosts::calibrate(Occlusion model, const SimdTimingTable& timing) {
    CalibrationTile t;
    FieldPassSettings settings;
    settings.model = model;
    settings.normalOffset = 0.5f;
    KernelCosts k;
    k.model = model;
    k.depthBounds = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
        depthBoundsPass(m, t.view(rows, iterations));
    });
    k.touchedVoxels = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
        touchedVoxelsPass(m, t.view(rows, iterations), t.record_, t.range(rows, iterations), settings);
    });
    k.evaluate = fit(timing, [&](Counted& m, std::uint32_t rows, std::uint32_t iterations) {
        const PassRange range = t.range(rows, iterations);
        evaluateFieldPass(m, t.view(rows, iterations), t.record_, t.texture_, t.window_, std::span(&range, 1),
                          settings);
    });
    {
        const PassRange two[2] = {t.range(1, 3), t.range(1, 3)};
        const std::int64_t c2 = static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) {
            evaluateFieldPass(m, t.view(1, 3), t.record_, t.texture_, t.window_, std::span(two), settings);
        }));
        k.evaluateRange =
            c2 - static_cast<std::int64_t>(k.evaluate.cycles(1, 3)) - k.evaluate.perRow - 3 * k.evaluate.perIteration;
    }
    k.blockBounds = fit(timing, [&](Counted& m, std::uint32_t blocks, std::uint32_t rowsInBlock) {
        blockBoundsPass(m, t.view(rowsInBlock, 3), t.blockBounds_, 0, 1, 0, blocks);
    });
    k.blockFrustum = cyclesOf(timing, [&](Counted& m) { spu::blockFrustum(m.base(), t.frustumInputs_); });
    k.pack = fit(timing, [&](Counted& m, std::uint32_t rowGroups, std::uint32_t iterations) {
        packPass(m, t.view(rowGroups * kUnroll, iterations));  // kUnroll rows an iteration
    });
    k.fill = fit(timing, [&](Counted& m, std::uint32_t rowGroups, std::uint32_t iterations) {
        fillPass(m, t.view(rowGroups * kUnroll, iterations));
    });
    const auto emptyMinusFull = [&](auto&& run) {
        const auto c = [&](bool receivers) {
            return static_cast<std::int64_t>(cyclesOf(timing, [&](Counted& m) { run(m, t.view(1, 3, receivers)); }));
        };
        return c(false) - c(true);
    };
    k.emptyTile = emptyMinusFull([&](Counted& m, const TileView& v) { depthBoundsPass(m, v); });
    k.untouchedField = emptyMinusFull(
        [&](Counted& m, const TileView& v) { touchedVoxelsPass(m, v, t.record_, t.range(1, 3), settings); });
    auto rectangle = [&](bool outside) {
        return cyclesOf(timing, [&](Counted& m) {
            for (int op = 0; op < 4; ++op) m.scalarOp(Pipe::Even, 2);
            m.branch(false, outside);
        });
    };
    k.rectangleMiss = rectangle(true);
    k.rectangleHit = rectangle(false);
    k.frustumMiss = cyclesOf(timing, [&](Counted& m) { fieldMissesTile(m, t.missRecord_, t.frustum_); });
    k.frustumHit = cyclesOf(timing, [&](Counted& m) { fieldMissesTile(m, t.hitRecord_, t.frustum_); });
    return k;
}

}  // namespace aof::spu

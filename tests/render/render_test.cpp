// The face renderer: normals, paint, FAP playback, and pictures compared pixel by pixel — the
// mouth darkens as the jaw opens, a smile changes the lip corners and not the forehead.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <Eigen/Geometry>

#include "core/error.h"
#include "render/face_renderer.h"
#include "render/face_scene.h"
#include "render/fap_playback.h"
#include "render/vertex_normals.h"
#include "tests/render/render_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

using render::FaceRenderer;
using render::RgbImage;

TEST(VertexNormals, PointOutOfAnOctahedronAndFollowARotation) {
  // Vertices ±x, ±y, ±z; every face counter-clockwise seen from outside.
  Eigen::Matrix3Xf vertices(3, 6);
  vertices << 1, -1, 0, 0, 0, 0,  //
      0, 0, 1, -1, 0, 0,          //
      0, 0, 0, 0, 1, -1;
  const std::vector<std::array<int, 3>> triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                                     {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  auto rng = Rng(1);
  std::uniform_real_distribution<float> angle(-3.1f, 3.1f);
  const Eigen::Matrix3f rotation = (Eigen::AngleAxisf(angle(rng), Eigen::Vector3f::UnitX()) *
                                    Eigen::AngleAxisf(angle(rng), Eigen::Vector3f::UnitY()))
                                       .toRotationMatrix();
  const Eigen::Matrix3Xf turned = rotation * vertices;
  Eigen::Matrix3Xf normals;
  render::ComputeVertexNormals(turned, triangles, normals);
  ASSERT_EQ(normals.cols(), 6);
  for (int v = 0; v < 6; ++v) EXPECT_LT((normals.col(v) - turned.col(v)).norm(), 1e-5f) << v;
}

TEST(FapPlayback, HoldsTheLastSentValueAsMpeg4PlayersDo) {
  core::FapSequence sequence(6, 25.0);
  sequence.Set(0, 3, 100);
  sequence.Set(3, 3, 300);
  sequence.Set(2, 5, -40);  // first sent in frame 2: neutral before
  const render::FapPlayback playback(sequence);
  ASSERT_EQ(playback.frame_count(), 6);
  const double open_jaw[] = {100, 100, 100, 300, 300, 300};
  const double raise_b_midlip[] = {0, 0, -40, -40, -40, -40};
  for (int f = 0; f < 6; ++f) {
    EXPECT_EQ(playback.Frame(f)[2], open_jaw[f]) << f;
    EXPECT_EQ(playback.Frame(f)[4], raise_b_midlip[f]) << f;
    EXPECT_EQ(playback.Frame(f)[3], 0.0) << f;  // never sent
  }
  EXPECT_EQ(playback.FrameAt(0.0), 0);
  EXPECT_EQ(playback.FrameAt(0.12), 3);  // 0.12 × 25 is 3 only up to rounding
  EXPECT_EQ(playback.FrameAt(0.079), 1);
  EXPECT_EQ(playback.FrameAt(99.0), 5);
  EXPECT_EQ(playback.FrameAt(-1.0), 0);
}

TEST(FaceLook, PaintsLipsRedderAndBrowsDarkerThanTheSkin) {
  const face::FaceModel& model = ShippedModel();
  const auto colours = render::SurfaceColours(model.mesh, model.rig, {});
  auto colour_of = [&](const char* point) { return colours[static_cast<std::size_t>(model.rig.FeaturePointVertex(point))]; };
  const auto skin = colour_of("5.1");  // cheek
  // The middle of the lower lip: the vertex nearest the midpoint of its outer (8.2) and inner (2.3) points.
  const Eigen::Vector3d middle = 0.5 * (model.mesh.vertices[static_cast<std::size_t>(model.rig.FeaturePointVertex("8.2"))] +
                                        model.mesh.vertices[static_cast<std::size_t>(model.rig.FeaturePointVertex("2.3"))]);
  std::size_t nearest = 0;
  for (std::size_t v = 0; v < model.mesh.vertices.size(); ++v)
    if ((model.mesh.vertices[v] - middle).norm() < (model.mesh.vertices[nearest] - middle).norm()) nearest = v;
  const auto lip = colours[nearest], border = colour_of("8.1"), brow = colour_of("4.3");
  auto luma = [](const std::array<std::uint8_t, 3>& c) { return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]; };
  EXPECT_EQ(skin[0], 219);  // the skin colour 0.86, 0.66, 0.56 as bytes
  EXPECT_EQ(skin[1], 168);
  EXPECT_NEAR(lip[1], 99, 3);  // the lip colour 0.72, 0.39, 0.38: much less green, about as red
  EXPECT_NEAR(lip[0], 184, 3);
  EXPECT_NEAR(border[1], 0.5 * (99 + 168), 8) << "the vermilion border (8.1) is blended half-way";
  EXPECT_LT(luma(brow), luma(skin) - 70);
  render::FaceLook bad;
  bad.lip_colour[1] = 1.5;
  try {
    bad.Check();
    FAIL() << "a colour channel of 1.5 passed";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("lip_colour"), std::string::npos) << error.what();
  }
}

class FaceRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!HaveDisplay()) GTEST_SKIP();
    render::RenderSettings settings;
    settings.width = 480;
    settings.height = 360;
    renderer_ = std::make_unique<FaceRenderer>(ShippedModel(), settings);
  }
  RgbImage Render(const std::map<int, double>& values) {
    face::FapValues faps = face::FapValues::Zero();
    for (const auto& [id, value] : values) faps[id - 1] = value;
    RgbImage image;
    renderer_->Render(faps, image);
    return image;
  }
  std::unique_ptr<FaceRenderer> renderer_;
};

TEST_F(FaceRendererTest, FrontViewShowsTheFaceTheRightWayRound) {
  const RgbImage neutral = Render({});
  ASSERT_EQ(neutral.width, 480);
  ASSERT_EQ(neutral.height, 360);
  // Seen from the front, the face's left (+x, lip corner 8.3) is on the picture's right.
  EXPECT_GT(FeaturePixel(*renderer_, "8.3").x(), 240.0);
  EXPECT_LT(FeaturePixel(*renderer_, "8.4").x(), 240.0);
  // Forehead above the chin (rows grow downward).
  EXPECT_LT(FeaturePixel(*renderer_, "11.1").y(), FeaturePixel(*renderer_, "2.1").y());
  // The corner is background, the pupils dark, the cheek skin-coloured.
  const auto& background = render::FaceLook{}.background;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(neutral.Pixel(2, 2)[c], background[static_cast<std::size_t>(c)] * 255.0, 2.0);
  EXPECT_LT(render::MeanLuma(neutral, BoxAround(FeaturePixel(*renderer_, "3.5"), 1)), 50.0);
  EXPECT_LT(render::MeanLuma(neutral, BoxAround(FeaturePixel(*renderer_, "3.6"), 1)), 50.0);
  const std::uint8_t* cheek = neutral.Pixel(static_cast<int>(FeaturePixel(*renderer_, "5.1").x()),
                                            static_cast<int>(FeaturePixel(*renderer_, "5.1").y()));
  EXPECT_GT(cheek[0], cheek[2] + 30);  // warm: red well above blue
  // The same frame twice gives the same pixels (the comparisons below rely on it).
  EXPECT_EQ(Render({}).pixels, neutral.pixels);
}

TEST_F(FaceRendererTest, MouthDarkensAsTheJawOpens) {
  auto rng = Rng(2);
  const double open_jaw = std::uniform_real_distribution<double>(500.0, 800.0)(rng);
  // The box between the inner lip middles, a third of the mouth wide, below the upper incisors'
  // edge (9.10), which shows when the lips part.
  const Eigen::Vector2d centre = 0.5 * (FeaturePixel(*renderer_, "2.2") + FeaturePixel(*renderer_, "2.3"));
  const double mouth_width = (FeaturePixel(*renderer_, "2.4") - FeaturePixel(*renderer_, "2.5")).norm();
  const int half = static_cast<int>(mouth_width / 6);
  const int top = std::max(static_cast<int>(centre.y()), static_cast<int>(FeaturePixel(*renderer_, "9.10").y()) + 1);
  const render::PixelBox box{static_cast<int>(centre.x()) - half, top, static_cast<int>(centre.x()) + half,
                             static_cast<int>(centre.y()) + half};
  const double neutral = render::MeanLuma(Render({}), box);
  const double half_open = render::MeanLuma(Render({{3, 0.5 * open_jaw}}), box);
  const double open = render::MeanLuma(Render({{3, open_jaw}}), box);
  EXPECT_GT(neutral, 100.0) << "closed lips are lip-coloured";
  EXPECT_LT(open, 45.0) << "open_jaw " << open_jaw << ": the dark mouth shows";
  EXPECT_LT(half_open, neutral - 20.0);
  EXPECT_LT(open, half_open);
  // Opening the jaw leaves the eyes alone.
  const render::PixelBox eye = BoxAround(FeaturePixel(*renderer_, "3.5"), 6);
  EXPECT_LT(render::MeanAbsDifference(Render({}), Render({{3, open_jaw}}), eye), 0.5);
}

TEST_F(FaceRendererTest, SmileChangesTheLipCornersNotTheForehead) {
  auto rng = Rng(3);
  std::uniform_real_distribution<double> amount(200.0, 320.0);
  const double raise = amount(rng), stretch = 0.5 * amount(rng);
  // raise_l/r_cornerlip (12, 13) and their outer twins (59, 60), stretched (6, 7, 53, 54).
  const RgbImage neutral = Render({});
  const RgbImage smile = Render({{12, raise}, {13, raise}, {59, raise}, {60, raise},
                                 {6, stretch}, {7, stretch}, {53, stretch}, {54, stretch}});
  for (const char* corner : {"8.3", "8.4"}) {
    const double change = render::MeanAbsDifference(neutral, smile, BoxAround(FeaturePixel(*renderer_, corner), 8));
    EXPECT_GT(change, 8.0) << "lip corner " << corner << " (raise " << raise << ", stretch " << stretch << ")";
  }
  // The forehead: midway between the top of the face (11.1) and the inner brows.
  const Eigen::Vector2d brows = 0.5 * (FeaturePixel(*renderer_, "4.1") + FeaturePixel(*renderer_, "4.2"));
  const Eigen::Vector2d forehead = 0.5 * (brows + FeaturePixel(*renderer_, "11.1"));
  EXPECT_LT(render::MeanAbsDifference(neutral, smile, BoxAround(forehead, 15)), 0.5);
  // The three-quarter view shows the same smile from elsewhere: another picture entirely.
  renderer_->SetView(render::View::kThreeQuarter);
  EXPECT_GT(render::MeanAbsDifference(neutral, Render({}), {0, 0, 480, 360}), 5.0);
  EXPECT_GT(FeaturePixel(*renderer_, "8.3").x() - FeaturePixel(*renderer_, "8.4").x(), 0.0);
}

TEST(RenderSettings, RefusesSizesOutsideTheRule) {
  render::RenderSettings settings;
  settings.width = 8;
  try {
    settings.Check();
    FAIL() << "width 8 passed";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("width = 8"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace facecap::test

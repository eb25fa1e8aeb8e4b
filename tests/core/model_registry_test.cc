// ModelRegistry: registration, creation with options, names and errors.
#include "macrocal/model_registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "builtin/builtin_models.h"
#include "ranging/tof_model.h"

namespace macrocal {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

// A factory that records the options it was given and builds a TOF model.
struct RecordingFactory {
  std::shared_ptr<nlohmann::json> seen = std::make_shared<nlohmann::json>();
  std::shared_ptr<int> calls = std::make_shared<int>(0);
  ModelRegistry::Factory Get() const {
    auto s = seen;
    auto c = calls;
    return
        [s,
         c](const nlohmann::json& options) -> Result<std::unique_ptr<Model>> {
          *s = options;
          ++*c;
          return std::unique_ptr<Model>(
              new ranging::TofModel(ranging::TofOptions{"mm"}));
        };
  }
};

Result<std::unique_ptr<Model>> Failing(const nlohmann::json&) {
  return InvalidArgument("bad options for failing");
}

TEST(ModelRegistry, EmptyRegistry) {
  ModelRegistry registry;
  EXPECT_THAT(registry.Names(), IsEmpty());
  Result<std::unique_ptr<Model>> m = registry.Create("tof", {});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(m.status().message(), HasSubstr("'tof'"));
  EXPECT_EQ(registry.Summary("tof"), "");
}

TEST(ModelRegistry, RegisterThenCreatePassesTheOptions) {
  ModelRegistry registry;
  RecordingFactory factory;
  ASSERT_TRUE(registry.Register("fake", "a fake model", factory.Get()).ok());
  const nlohmann::json options = {{"unit", "mm"}, {"depth", 3}};
  Result<std::unique_ptr<Model>> m = registry.Create("fake", options);
  ASSERT_TRUE(m.ok()) << m.status().message();
  ASSERT_NE(m->get(), nullptr);
  EXPECT_EQ((*m)->name(), "tof");
  EXPECT_EQ((*m)->calibrated_unit(), "mm");
  EXPECT_EQ(*factory.seen, options);
  EXPECT_EQ(*factory.calls, 1);
  EXPECT_EQ(registry.Summary("fake"), "a fake model");
  EXPECT_THAT(registry.Names(), ElementsAre("fake"));
}

TEST(ModelRegistry, NamesListsEveryModelInNameOrder) {
  ModelRegistry registry;
  RecordingFactory factory;
  for (const char* name : {"zeta", "alpha", "mid"}) {
    ASSERT_TRUE(registry.Register(name, name, factory.Get()).ok());
  }
  EXPECT_THAT(registry.Names(), ElementsAre("alpha", "mid", "zeta"));
  EXPECT_EQ(registry.Summary("mid"), "mid");
}

TEST(ModelRegistry, DuplicateRegistrationIsAnErrorAndKeepsTheFirst) {
  ModelRegistry registry;
  RecordingFactory first, second;
  ASSERT_TRUE(registry.Register("m", "first", first.Get()).ok());
  const Status s = registry.Register("m", "second", second.Get());
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("'m'"));
  EXPECT_EQ(registry.Summary("m"), "first");
  EXPECT_THAT(registry.Names(), ElementsAre("m"));
  ASSERT_TRUE(registry.Create("m", {}).ok());
  EXPECT_EQ(*first.calls, 1);
  EXPECT_EQ(*second.calls, 0);
}

TEST(ModelRegistry, UnknownNameListsTheKnownOnes) {
  ModelRegistry registry;
  RecordingFactory factory;
  ASSERT_TRUE(registry.Register("tof", "", factory.Get()).ok());
  ASSERT_TRUE(registry.Register("rssi", "", factory.Get()).ok());
  Result<std::unique_ptr<Model>> m = registry.Create("tdoa", {});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(m.status().message(),
              AllOf(HasSubstr("'tdoa'"), HasSubstr("rssi, tof")));
  EXPECT_EQ(*factory.calls, 0);
  // Names are exact.
  EXPECT_FALSE(registry.Create("TOF", {}).ok());
}

TEST(ModelRegistry, FactoryErrorsArePassedThrough) {
  ModelRegistry registry;
  ASSERT_TRUE(registry.Register("failing", "", &Failing).ok());
  Result<std::unique_ptr<Model>> m = registry.Create("failing", {});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(m.status().message(), "bad options for failing");
}

TEST(ModelRegistry, BuiltinModelsHaveTof) {
  const ModelRegistry& builtin = BuiltinModels();
  EXPECT_THAT(builtin.Names(), ::testing::Contains("tof"));
  EXPECT_FALSE(builtin.Summary("tof").empty());
  Result<std::unique_ptr<Model>> m =
      builtin.Create("tof", {{"unit", "cm"}, {"tie_tx_rx", true}});
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ((*m)->name(), "tof");
  EXPECT_EQ((*m)->options()["tie_tx_rx"], true);
  EXPECT_EQ((*m)->calibrated_unit(), "cm");
  // Options the factory rejects come back as its error.
  EXPECT_FALSE(builtin.Create("tof", {{"no_such_option", 1}}).ok());
  // Registering the built-ins again into the same registry is refused.
  ModelRegistry twice;
  RegisterBuiltinModels(twice);
  EXPECT_FALSE(twice.Register("tof", "", &ranging::TofModel::Create).ok());
}

}  // namespace
}  // namespace macrocal

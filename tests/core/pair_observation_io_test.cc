// ReadPairObservations: columns by name, optional reference and weight,
// device interning, and an error naming file, line and column for every bad
// field.
#include "macrocal/pair_observation_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "macrocal/csv_table.h"
#include "macrocal/model.h"

namespace macrocal {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

PairColumns Ranging() {
  PairColumns c;
  c.source = "transmitter";
  c.target = "receiver";
  c.value = "measured";
  c.reference = "truth";
  c.weight = "weight";
  c.reference_must_be_positive = true;
  return c;
}

Result<PairObservations> Read(const std::string& text,
                              PairColumns columns = Ranging(),
                              PairReadOptions options = {}) {
  Result<CsvTable> table = CsvTable::Parse(text, "name.csv");
  EXPECT_TRUE(table.ok()) << table.status().message();
  if (!table.ok()) return table.status();
  return ReadPairObservations(*table, columns, options);
}

// The message of a read that must fail with kInvalidInput.
std::string Error(const std::string& text, PairColumns columns = Ranging(),
                  PairReadOptions options = {}) {
  Result<PairObservations> r = Read(text, columns, options);
  EXPECT_FALSE(r.ok()) << "expected an error for:\n" << text;
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput)
      << r.status().message();
  return r.status().message();
}

TEST(ReadPairObservations, ColumnsInAnyOrderExtraColumnsIgnored) {
  Result<PairObservations> r = Read(
      "note,measured,receiver,extra,truth,transmitter\n"
      "hello,10.5,b,x,10,a\n"
      "\"q,uoted\",20.25,a,y,20,b\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PairObservations& obs = *r;
  ASSERT_EQ(obs.size(), 2);
  EXPECT_THAT(obs.devices.names(), ElementsAre("a", "b"));
  EXPECT_THAT(obs.source, ElementsAre(0, 1));
  EXPECT_THAT(obs.target, ElementsAre(1, 0));
  EXPECT_THAT(obs.value, ElementsAre(10.5, 20.25));
  ASSERT_TRUE(obs.has_reference());
  EXPECT_THAT(obs.reference, ElementsAre(10.0, 20.0));
  EXPECT_TRUE(obs.weight.empty());
  EXPECT_EQ(obs.weight_of(1), 1.0);
  EXPECT_THAT(obs.input_row, ElementsAre(0, 1));
}

TEST(ReadPairObservations, ReferenceAndWeightAreOptional) {
  Result<PairObservations> r = Read("transmitter,receiver,measured\na,b,1\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 1);
  EXPECT_FALSE(r->has_reference());
  EXPECT_TRUE(r->reference.empty());
  EXPECT_TRUE(r->weight.empty());
}

TEST(ReadPairObservations, WeightsAreRead) {
  Result<PairObservations> r = Read(
      "weight,transmitter,receiver,measured\n"
      "2,a,b,1\n"
      "0.25,b,a,1\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_THAT(r->weight, ElementsAre(2.0, 0.25));
  EXPECT_EQ(r->weight_of(1), 0.25);
  EXPECT_FALSE(r->has_reference());
}

TEST(ReadPairObservations, RequireReference) {
  PairReadOptions options;
  options.require_reference = true;
  const std::string message =
      Error("transmitter,receiver,measured\na,b,1\n", Ranging(), options);
  EXPECT_THAT(message, AllOf(HasSubstr("name.csv:1"), HasSubstr("'truth'")));
  // With the column present it reads.
  Result<PairObservations> r = Read(
      "transmitter,receiver,measured,truth\na,b,1,1\n", Ranging(), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->has_reference());
}

TEST(ReadPairObservations, AnEmptyReferenceIsAnErrorUnlessAllowed) {
  const std::string text =
      "transmitter,receiver,measured,truth\na,b,1,2\nb,a,1,\n";
  EXPECT_THAT(Error(text),
              AllOf(HasSubstr("name.csv:3:4"), HasSubstr("truth is empty"),
                    HasSubstr("--method auto")));
  PairReadOptions options;
  options.allow_missing_reference = true;
  Result<PairObservations> r = Read(text, Ranging(), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->reference.size(), 2u);
  EXPECT_EQ(r->reference[0], 2.0);
  EXPECT_TRUE(std::isnan(r->reference[1]));
  // A field that is not empty is still checked.
  EXPECT_THAT(Error("transmitter,receiver,measured,truth\na,b,1,x\n", Ranging(),
                    options),
              HasSubstr("name.csv:2:4"));
}

TEST(ReadPairObservations, DevicesAreInternedInFirstSeenOrder) {
  // Source before target within a row.
  Result<PairObservations> r = Read(
      "transmitter,receiver,measured\n"
      "n7,n3,1\n"
      "n3,n9,1\n"
      "n1,n7,1\n"
      "n9,n1,1\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_THAT(r->devices.names(), ElementsAre("n7", "n3", "n9", "n1"));
  EXPECT_THAT(r->source, ElementsAre(0, 1, 3, 2));
  EXPECT_THAT(r->target, ElementsAre(1, 2, 0, 3));
}

TEST(ReadPairObservations, RepeatedRowsAreKept) {
  Result<PairObservations> r = Read(
      "transmitter,receiver,measured,truth\n"
      "a,b,1.5,1\n"
      "a,b,1.5,1\n"
      "a,b,1.75,1\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 3);
  EXPECT_THAT(r->source, ElementsAre(0, 0, 0));
  EXPECT_THAT(r->target, ElementsAre(1, 1, 1));
  EXPECT_THAT(r->value, ElementsAre(1.5, 1.5, 1.75));
  EXPECT_EQ(r->devices.size(), 2);
}

TEST(ReadPairObservations, GenericColumnNames) {
  // The default PairColumns names; a non-positive reference is fine when
  // the model does not need it positive.
  Result<PairObservations> r = Read(
      "value,target,source,reference\n"
      "1,y,x,-3\n"
      "2,x,y,0\n",
      PairColumns());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_THAT(r->reference, ElementsAre(-3.0, 0.0));
  EXPECT_THAT(r->devices.names(), ElementsAre("x", "y"));
}

TEST(ReadPairObservations, BadNumberNamesFileLineAndColumn) {
  const std::string message = Error(
      "transmitter,receiver,measured,truth\n"
      "a,b,1,1\n"
      "a,c,abc,1\n");
  EXPECT_THAT(message, AllOf(HasSubstr("name.csv:3:3"), HasSubstr("abc"),
                             HasSubstr("measured")));
}

TEST(ReadPairObservations, NumberWithTrailingTextIsRejected) {
  EXPECT_THAT(Error("transmitter,receiver,measured\na,b,1.5m\n"),
              HasSubstr("name.csv:2:3"));
}

TEST(ReadPairObservations, EmptyValueIsRejected) {
  EXPECT_THAT(Error("transmitter,receiver,measured\na,b,\n"),
              HasSubstr("name.csv:2:3"));
}

TEST(ReadPairObservations, NanAndInfinityAreRejected) {
  EXPECT_THAT(Error("transmitter,receiver,measured\na,b,1\nb,a,nan\n"),
              HasSubstr("name.csv:3:3"));
  EXPECT_THAT(Error("measured,transmitter,receiver,truth\n1,a,b,inf\n"),
              HasSubstr("name.csv:2:4"));
  EXPECT_THAT(Error("transmitter,receiver,measured,weight\na,b,1,NaN\n"),
              HasSubstr("name.csv:2:4"));
}

TEST(ReadPairObservations, LineNumbersCountBlankLines) {
  // Line 1 header, line 2 a row, line 3 blank, line 4 the bad row.
  EXPECT_THAT(Error("transmitter,receiver,measured\na,b,1\n\na,b,x\n"),
              HasSubstr("name.csv:4:3"));
}

TEST(ReadPairObservations, NonPositiveTruthIsRejectedWhenItMustBePositive) {
  for (const char* truth : {"0", "-1.5", "-0"}) {
    SCOPED_TRACE(truth);
    const std::string message =
        Error(std::string("transmitter,receiver,measured,truth\n"
                          "a,b,1,2\n"
                          "b,a,1,") +
              truth + "\n");
    EXPECT_THAT(message, AllOf(HasSubstr("name.csv:3:4"), HasSubstr("truth"),
                               HasSubstr(truth)));
  }
}

TEST(ReadPairObservations, NonPositiveWeightIsRejected) {
  for (const char* weight : {"0", "-2"}) {
    SCOPED_TRACE(weight);
    const std::string message =
        Error(std::string("weight,transmitter,receiver,measured\n") + weight +
              ",a,b,1\n");
    EXPECT_THAT(message, AllOf(HasSubstr("name.csv:2:1"), HasSubstr("weight")));
  }
  // Also when the reference need not be positive.
  EXPECT_THAT(Error("source,target,value,weight\na,b,1,0\n", PairColumns()),
              HasSubstr("name.csv:2:4"));
}

TEST(ReadPairObservations, SelfPairIsRejected) {
  const std::string message = Error(
      "transmitter,receiver,measured\n"
      "a,b,1\n"
      "c,c,1\n");
  EXPECT_THAT(message, AllOf(HasSubstr("name.csv:3:"), HasSubstr("'c'")));
  EXPECT_THAT(message, HasSubstr("name.csv:3:2"));  // the receiver field
}

TEST(ReadPairObservations, EmptyIdsAreRejected) {
  EXPECT_THAT(Error("transmitter,receiver,measured\n,b,1\n"),
              HasSubstr("name.csv:2:1"));
  EXPECT_THAT(Error("transmitter,receiver,measured\na,,1\n"),
              HasSubstr("name.csv:2:2"));
  // Spaces around an unquoted field are trimmed: still empty.
  EXPECT_THAT(Error("transmitter,receiver,measured\na,  ,1\n"),
              HasSubstr("name.csv:2:2"));
  EXPECT_THAT(Error("measured,receiver,transmitter\n1,b,\"\"\n"),
              HasSubstr("name.csv:2:3"));
}

TEST(ReadPairObservations, MissingColumnsAreNamed) {
  EXPECT_THAT(Error("receiver,measured\nb,1\n"),
              AllOf(HasSubstr("name.csv:1"), HasSubstr("'transmitter'"),
                    HasSubstr("receiver, measured")));
  EXPECT_THAT(Error("transmitter,measured\na,1\n"),
              AllOf(HasSubstr("name.csv:1"), HasSubstr("'receiver'")));
  EXPECT_THAT(Error("transmitter,receiver,truth\na,b,1\n"),
              AllOf(HasSubstr("name.csv:1"), HasSubstr("'measured'")));
  // Names are exact: case matters.
  EXPECT_THAT(Error("Transmitter,receiver,measured\na,b,1\n"),
              HasSubstr("'transmitter'"));
}

TEST(ReadPairObservations, HeaderOnlyFile) {
  EXPECT_THAT(Error("transmitter,receiver,measured\n"),
              AllOf(HasSubstr("name.csv"), HasSubstr("no observations")));
  PairReadOptions options;
  options.allow_empty = true;
  Result<PairObservations> r =
      Read("transmitter,receiver,measured,truth\n", Ranging(), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 0);
  EXPECT_EQ(r->devices.size(), 0);
  EXPECT_THAT(r->source, IsEmpty());
}

TEST(ReadPairObservations, MissingColumnIsReportedBeforeEmptiness) {
  EXPECT_THAT(Error("transmitter,receiver\n"), HasSubstr("'measured'"));
}

TEST(ReadPairObservations, QuotedIdsAndNumbersWithExponents) {
  Result<PairObservations> r = Read(
      "transmitter,receiver,measured,truth\n"
      "\"node, one\",\"node \"\"2\"\"\",1.5e2,+2E-1\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_THAT(r->devices.names(), ElementsAre("node, one", "node \"2\""));
  EXPECT_THAT(r->value, ElementsAre(150.0));
  EXPECT_THAT(r->reference, ElementsAre(0.2));
}

}  // namespace
}  // namespace macrocal

#include "affordance_csv.h"

#include <gtest/gtest.h>

#include <string>

#include "error.h"
#include "expect_error.h"

namespace grasp {
namespace {

// The message of the invalid_input error parsing `text` throws; fails the test if none.
std::string csv_error(const std::string& text) {
  try {
    parse_affordance_csv(text);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidInput);
    return e.what();
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return "";
}

void expect_error(const std::string& text, const std::string& line, const std::string& what) {
  const std::string message = csv_error(text);
  EXPECT_NE(message.find("CSV line " + line + ":"), std::string::npos)
      << "expected line " << line << " in: " << message;
  EXPECT_NE(message.find(what), std::string::npos) << "expected '" << what << "' in: " << message;
}

TEST(ParseAffordanceCsv, ReadsTheReferenceLayout) {
  const auto columns = parse_affordance_csv(
      ",Mug,Apple\n"
      "MediumWrap,0.5,0.0\n"
      "PowerSphere,0.0,0.75\n"
      "Prismatic_2-finger,0.5,0.25\n");
  ASSERT_EQ(columns.size(), 2u);
  EXPECT_EQ(columns[0].object, "Mug");
  EXPECT_EQ(columns[1].object, "Apple");
  ASSERT_EQ(columns[0].values.size(), 3u);
  // Grasp names are passed on as written; the service resolves them.
  EXPECT_EQ(columns[0].values[2].first, "Prismatic_2-finger");
  EXPECT_DOUBLE_EQ(columns[0].values[0].second, 0.5);
  EXPECT_DOUBLE_EQ(columns[1].values[1].second, 0.75);
}

TEST(ParseAffordanceCsv, AcceptsBomCrlfQuotesAndBlankTrailingLines) {
  const auto columns = parse_affordance_csv(
      "\xEF\xBB\xBF\"\",\"Mug, large\",\"Say \"\"hi\"\"\"\r\n"
      "\"Medium Wrap\", 1 ,2\r\n"
      "tripod,0,1e0\r\n"
      "\r\n"
      ",,\r\n");
  ASSERT_EQ(columns.size(), 2u);
  EXPECT_EQ(columns[0].object, "Mug, large");
  EXPECT_EQ(columns[1].object, "Say \"hi\"");
  EXPECT_EQ(columns[0].values[0].first, "Medium Wrap");
  EXPECT_DOUBLE_EQ(columns[0].values[0].second, 1.0);
  EXPECT_DOUBLE_EQ(columns[1].values[1].second, 1.0);
}

TEST(ParseAffordanceCsv, AcceptsOldMacLineEndsAndNoFinalNewline) {
  const auto columns = parse_affordance_csv(",Mug\rtripod,1\rlateral,3");
  ASSERT_EQ(columns.size(), 1u);
  ASSERT_EQ(columns[0].values.size(), 2u);
  EXPECT_DOUBLE_EQ(columns[0].values[1].second, 3.0);
}

TEST(ParseAffordanceCsv, EveryMalformedFileNamesTheLine) {
  expect_error("", "1", "empty");
  expect_error("\n\n", "1", "empty");
  expect_error("Mug\ntripod\n", "1", "header");
  expect_error(",Mug\n", "2", "no grasp rows");
  expect_error(",Mug,\ntripod,1,1\n", "1", "column 3 has no object name");
  expect_error(",Mug,mug\ntripod,1,1\n", "1", "appears twice");
  expect_error(",Mug\ntripod,1\nlateral,1,2\n", "3", "has 3 cells, the header has 2");
  expect_error(",Mug\ntripod\n", "2", "has 1 cells");
  expect_error(",Mug\ntripod,1\n\nlateral,1\n", "3", "empty row");
  expect_error(",Mug\nSpock Grip,1\n", "2", "unknown grasp type 'Spock Grip'");
  expect_error(",Mug\nMediumWrap,1\nmedium_wrap,2\n", "3", "appears twice");
  expect_error(",Mug\ntripod,abc\n", "2", "column 2: 'abc' is not a finite number");
  expect_error(",Mug\ntripod,1x\n", "2", "is not a finite number");
  expect_error(",Mug\ntripod, \n", "2", "an empty cell");
  expect_error(",Mug\ntripod,-0.5\n", "2", "negative");
  expect_error(",Mug\ntripod,nan\n", "2", "is not a finite number");
  expect_error(",Mug\ntripod,inf\n", "2", "is not a finite number");
  expect_error(",Mug\ntripod,1e999\n", "2", "is not a finite number");
  expect_error(",Mug,Cup\ntripod,1,0\nlateral,2,0\n", "1", "'Cup' has only zeros");
  expect_error(",Mug\ntri\"pod,1\n", "2", "quote inside an unquoted cell");
  expect_error(",Mug\n\"tripod\"x,1\n", "2", "text after a closing quote");
  expect_error(",Mug\ntripod,\"1\n", "2", "not closed");
}

// A NUL in a cell ended the message there ("CSV line 2: column 2: '1"): what() is a C string.
TEST(ParseAffordanceCsv, ACellWithANulIsQuotedWhole) {
  EXPECT_GRASP_ERROR(parse_affordance_csv(std::string(",a\ntripod,1\0abc\n", 16)),
                     ErrorCode::kInvalidInput,
                     "CSV line 2: column 2: '1\\0abc' is not a finite number");
}

TEST(ParseAffordanceCsv, LineNumbersCountNewlinesInsideQuotedCells) {
  // The header's quoted cell spans two lines, so the bad row is the file's third line.
  expect_error(",\"Mug\nlarge\"\ntripod,x\n", "3", "not a finite number");
}

TEST(FormatAffordanceCsv, WritesTheReferenceLayoutInTaxonomyOrder) {
  ObjectAffordance mug;
  mug.name = "mug";
  mug.counts = {{"tripod", 1}, {"medium_wrap", 3}};
  ObjectAffordance odd;
  odd.name = "box, \"big\"";
  odd.distribution = GraspDistribution{{"lateral", 1}};
  EXPECT_EQ(format_affordance_csv({mug, odd}, AffordanceKind::kVaried),
            ",mug,\"box, \"\"big\"\"\"\n"
            "medium_wrap,0.75,0\n"
            "tripod,0.25,0\n"
            "lateral,0,1\n");
  EXPECT_EQ(format_affordance_csv({mug}, AffordanceKind::kUniform),
            ",mug\nmedium_wrap,0.5\ntripod,0.5\n");
}

TEST(FormatAffordanceCsv, RoundTripsThroughTheParser) {
  ObjectAffordance a;
  a.name = "Spray bottle";
  a.counts = {{"medium_wrap", 2}, {"index_finger_extension", 1}};
  ObjectAffordance b;
  b.name = "pen";
  b.counts = {{"writing_tripod", 6}, {"tripod", 1}, {"lateral_tripod", 3}};
  const auto columns = parse_affordance_csv(format_affordance_csv({a, b}, AffordanceKind::kVaried));
  ASSERT_EQ(columns.size(), 2u);
  EXPECT_EQ(columns[0].object, "Spray bottle");
  EXPECT_EQ(columns[1].object, "pen");
  const auto value = [](const CsvColumn& column, const std::string& grasp) {
    for (const auto& [name, v] : column.values) {
      if (name == grasp) return v;
    }
    return -1.0;
  };
  EXPECT_NEAR(value(columns[0], "medium_wrap"), 2.0 / 3, 1e-8);
  EXPECT_NEAR(value(columns[0], "tripod"), 0.0, 0.0);
  EXPECT_NEAR(value(columns[1], "writing_tripod"), 0.6, 1e-8);
  EXPECT_NEAR(value(columns[1], "lateral_tripod"), 0.3, 1e-8);
}

// OWASP's advice against CSV injection: a spreadsheet runs a cell starting with = + - @ (or tab
// or CR) as a formula, so such a name is exported behind an apostrophe, which the import drops.
TEST(FormatAffordanceCsv, GuardsCellsASpreadsheetWouldRunAsFormulas) {
  const std::vector<std::string> names = {"=HYPERLINK(\"http://x.test\",\"y\")",
                                          "+1 cup",
                                          "-knife",
                                          "@SUM(A1:A9)",
                                          "\tcup",
                                          "\rbowl",
                                          "'=quoted already",
                                          "''@two",
                                          "it's",
                                          "a=b",
                                          "mug"};
  std::vector<ObjectAffordance> objects;
  for (const auto& name : names) {
    ObjectAffordance object;
    object.name = name;
    object.counts = {{"tripod", 1}};
    objects.push_back(object);
  }
  const std::string csv = format_affordance_csv(objects, AffordanceKind::kVaried);
  const std::string header = csv.substr(0, csv.find("\ntripod"));
  EXPECT_EQ(header,
            ",\"'=HYPERLINK(\"\"http://x.test\"\",\"\"y\"\")\",'+1 cup,'-knife,'@SUM(A1:A9),'\tcup,"
            "\"'\rbowl\",''=quoted already,'''@two,it's,a=b,mug");
  const auto columns = parse_affordance_csv(csv);
  ASSERT_EQ(columns.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(columns[i].object, names[i]);
}

TEST(ParseAffordanceCsv, DropsTheGuardApostropheOnlyBeforeAFormulaCharacter) {
  const auto columns = parse_affordance_csv(",'=one,'two,''+three,'5\n tripod,1,1,1,1\n");
  ASSERT_EQ(columns.size(), 4u);
  EXPECT_EQ(columns[0].object, "=one");
  EXPECT_EQ(columns[1].object, "'two");
  EXPECT_EQ(columns[2].object, "'+three");
  EXPECT_EQ(columns[3].object, "'5");
}

}  // namespace
}  // namespace grasp

namespace grasp {
namespace {

TEST(ParseAffordanceCsv, TheTaskLayoutHasATaskRowUnderTheObjects) {
  const auto columns = parse_affordance_csv(
      "object,mug,mug,Mug\ntask,,drink,hang\nmedium_wrap,3,1,0\nfixed_hook,1,0,2\n");
  ASSERT_EQ(columns.size(), 3u);
  EXPECT_EQ(columns[0].object, "mug");
  EXPECT_EQ(columns[0].task, "");
  EXPECT_EQ(columns[1].task, "drink");
  EXPECT_EQ(columns[2].object, "Mug");
  EXPECT_EQ(columns[2].task, "hang");
  EXPECT_EQ(columns[1].values, (NamedValues{{"medium_wrap", 1}, {"fixed_hook", 0}}));
  // The reference layout reads as before: no column has a task.
  for (const auto& column : parse_affordance_csv(",mug,pen\ntripod,1,2\n")) {
    EXPECT_EQ(column.task, "");
  }
}

TEST(ParseAffordanceCsv, ATaskLayoutProblemNamesItsLine) {
  expect_error("object,mug,mug\ntask,drink,Drink\ntripod,1,1\n", "1",
               "object 'mug' with task 'Drink' appears twice");
  expect_error("object,mug\ntask,drink,x\ntripod,1\n", "2", "has 3 cells");
  expect_error("object,mug\ntask,drink\n", "3", "no grasp rows");
  expect_error("object,mug\ntask,drink\ntripod,0\n", "1",
               "object 'mug' with task 'drink' has only zeros");
}

TEST(FormatAffordanceCsv, TheTaskLayoutWritesEachTaskBesideItsObjectAndReadsBack) {
  ObjectAffordance mug;
  mug.name = "mug";
  mug.counts = {{"medium_wrap", 1}};
  mug.tasks.push_back({"hang", {{"fixed_hook", 2}}, std::nullopt, 1});
  const std::string csv = format_task_affordance_csv({mug}, AffordanceKind::kVaried);
  EXPECT_EQ(csv, "object,mug,mug\ntask,,hang\nmedium_wrap,1,0\nfixed_hook,0,1\n");
  const auto columns = parse_affordance_csv(csv);
  ASSERT_EQ(columns.size(), 2u);
  EXPECT_EQ(columns[1].task, "hang");
  // The reference layout leaves tasks out.
  EXPECT_EQ(format_affordance_csv({mug}, AffordanceKind::kVaried), ",mug\nmedium_wrap,1\n");
}

}  // namespace
}  // namespace grasp

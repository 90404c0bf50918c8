#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <sstream>

#include "instruction_parser.h"
#include "memory_repository.h"
#include "seed_affordances.h"
#include "wordnet_lexicon.h"

namespace grasp {
namespace {

// The seed database, as a new server holds it.
test::MemoryRepository seed_repository() {
  test::MemoryRepository repository;
  for (const SeedObject& seed : seed_affordances()) {
    ObjectAffordance object;
    object.name = seed.name;
    object.aliases = seed.aliases;
    for (const auto& [grasp, count] : seed.counts) object.counts[grasp] = count;
    repository.add(std::move(object));
  }
  return repository;
}

struct Case {
  int line = 0;
  std::string instruction, object, task;
};

std::vector<Case> read_cases(const std::string& path) {
  std::ifstream in(path);
  std::vector<Case> out;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream fields(line);
    Case c;
    c.line = number;
    std::getline(fields, c.instruction, '\t');
    std::getline(fields, c.object, '\t');
    std::getline(fields, c.task, '\t');
    out.push_back(c);
  }
  return out;
}

// The written instruction set (data/instructions.tsv) against the seed database and WordNet:
// object accuracy at least 95%, task accuracy at least 90%, every miss listed.
TEST(InstructionSet, ObjectAndTaskAccuracyMeetTheirTargets) {
  const auto lexicon = std::make_shared<WordNetLexicon>();
  if (lexicon->unavailable_reason()) {
    GTEST_SKIP() << *lexicon->unavailable_reason() << " - this test needs Debian's wordnet-base";
  }
  const test::MemoryRepository repository = seed_repository();
  const ObjectLookup lookup(repository, lexicon);
  const std::vector<Case> cases =
      read_cases(GRASP_SOURCE_DIR "/tests/server/core/data/instructions.tsv");
  ASSERT_GE(cases.size(), 100u);
  int objects_right = 0, tasks_right = 0;
  std::ostringstream misses;
  for (const Case& c : cases) {
    const InstructionParse parse = parse_instruction(c.instruction, lookup);
    const std::string object = parse.object ? *parse.object->resolved.name : "-";
    const std::string task = parse.task.value_or("-");
    objects_right += object == c.object;
    tasks_right += task == c.task;
    if (object != c.object || task != c.task) {
      misses << "  line " << c.line << ": \"" << c.instruction << "\"\n    object " << object
             << (object == c.object ? "" : " (expected " + c.object + ")") << ", task " << task
             << (task == c.task ? "" : " (expected " + c.task + ")") << "\n";
      for (const auto& line : parse.evidence) misses << "      " << line << "\n";
    }
  }
  const double n = static_cast<double>(cases.size());
  const double object_accuracy = objects_right / n, task_accuracy = tasks_right / n;
  std::cout << "instruction set: " << cases.size() << " instructions, object accuracy "
            << object_accuracy * 100 << "% (" << objects_right << "), task accuracy "
            << task_accuracy * 100 << "% (" << tasks_right << ")\nmisses:\n"
            << misses.str();
  EXPECT_GE(object_accuracy, 0.95);
  EXPECT_GE(task_accuracy, 0.90);
}

}  // namespace
}  // namespace grasp

// RowFilter: the rows of an input file a command uses, chosen by the values
// of its columns (`--where COLUMN=VALUE`, repeatable): a row is kept when
// every condition holds. A condition holds when the field equals the value
// as text, or when both are finite numbers (ParseFiniteDouble) that are
// equal as doubles ("5" selects "5.0" and "5e0"). Each column must be in
// the file's header; otherwise reading fails naming the file, the column
// and the columns it has.
//
// The readers (csv_reader.h, and through it dataset.h) skip the rows that
// fail: the observations, the input rows that outputs carry through and the
// line numbers in messages are those of the rows kept, as if the file held
// only them (lines keep their numbers in the file).
#ifndef MACROCAL_ROW_FILTER_H_
#define MACROCAL_ROW_FILTER_H_

#include <string>
#include <string_view>
#include <vector>

#include "macrocal/status.h"

namespace macrocal {

struct RowCondition {
  std::string column;
  std::string value;
};

// Parses "COLUMN=VALUE" (split at the first '='; the column non-empty, the
// value may be empty: it selects empty fields).
Result<RowCondition> ParseRowCondition(std::string_view spec);

// "a=1, b=x" for messages.
std::string RowConditionsText(const std::vector<RowCondition>& conditions);

// Conditions bound to the columns of one header.
class RowFilter {
 public:
  RowFilter() = default;
  // Fails when a column is not in `header`: "<file>: --where COLUMN=VALUE:
  // no column 'COLUMN' (columns: ...)".
  static Result<RowFilter> Bind(const std::vector<RowCondition>& conditions,
                                const std::vector<std::string>& header,
                                const std::string& file);

  bool empty() const { return terms_.empty(); }
  // Whether a record whose field c is field(c) is kept.
  template <typename FieldOf>
  bool Keep(const FieldOf& field) const {
    for (const Term& term : terms_) {
      if (!Matches(term, field(term.column))) return false;
    }
    return true;
  }

 private:
  struct Term {
    int column = 0;
    std::string value;
    bool numeric = false;  // value is a finite number
    double number = 0;
  };
  static bool Matches(const Term& term, std::string_view field);
  std::vector<Term> terms_;
};

}  // namespace macrocal

#endif  // MACROCAL_ROW_FILTER_H_

#include "macrocal/row_filter.h"

#include <utility>

#include "macrocal/csv_table.h"

namespace macrocal {

Result<RowCondition> ParseRowCondition(std::string_view spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    return InvalidArgument("--where '" + std::string(spec) +
                           "': expected COLUMN=VALUE (e.g. channel=26)");
  }
  return RowCondition{std::string(spec.substr(0, eq)),
                      std::string(spec.substr(eq + 1))};
}

std::string RowConditionsText(const std::vector<RowCondition>& conditions) {
  std::string text;
  for (const RowCondition& c : conditions) {
    if (!text.empty()) text += ", ";
    text += c.column + "=" + c.value;
  }
  return text;
}

Result<RowFilter> RowFilter::Bind(const std::vector<RowCondition>& conditions,
                                  const std::vector<std::string>& header,
                                  const std::string& file) {
  RowFilter filter;
  for (const RowCondition& c : conditions) {
    int column = -1;
    for (size_t i = 0; i < header.size(); ++i) {
      if (header[i] == c.column) {
        column = static_cast<int>(i);
        break;
      }
    }
    if (column < 0) {
      std::string names;
      for (const std::string& h : header) {
        names += (names.empty() ? "" : ", ") + h;
      }
      return InvalidInput(file + ": --where " + c.column + "=" + c.value +
                          ": no column '" + c.column + "' (columns: " + names +
                          ")");
    }
    Term term;
    term.column = column;
    term.value = c.value;
    term.numeric = TryParseFiniteDouble(c.value, &term.number);
    filter.terms_.push_back(std::move(term));
  }
  return filter;
}

bool RowFilter::Matches(const Term& term, std::string_view field) {
  if (field == term.value) return true;
  if (!term.numeric) return false;
  double number = 0;
  return TryParseFiniteDouble(field, &number) && number == term.number;
}

}  // namespace macrocal

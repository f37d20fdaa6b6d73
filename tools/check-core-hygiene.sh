#!/usr/bin/env bash
# Fails if core/ uses the heap, exceptions, I/O, clocks, OS headers or dynamic Eigen.
# Run by ctest (label unit); a line may opt out only with a `hygiene-ok: <reason>` comment.
set -uo pipefail
core="${1:-$(dirname "${BASH_SOURCE[0]}")/../core}"
pattern='\bnew\b[^_]|\bdelete\b|malloc\(|calloc\(|realloc\(|\bfree\(|std::(vector|string|map|unordered_map|function|list|deque|shared_ptr|unique_ptr|thread|mutex|cout|cerr)|\bthrow\b|\btry\b|\bcatch\b|#include <(iostream|fstream|sstream|cstdio|stdio\.h|chrono|ctime|time\.h|thread|mutex|errno\.h|cerrno|unistd\.h|string|vector|map|functional|memory|stdexcept)>|#include <(linux|sys)/|Eigen::(MatrixXd|VectorXd|Dynamic)|\bDynamic\b|typeid|dynamic_cast'
hits=$(grep -rnE "$pattern" "$core" --include='*.hpp' --include='*.h' --include='*.cpp' \
  | grep -v 'hygiene-ok:' \
  | grep -vE '^[^:]+:[0-9]+:\s*//' \
  | grep -vE '= delete;')
if [ -n "$hits" ]; then
  echo "core/ must stay allocation-, exception-, I/O-, clock- and OS-free. Offending lines:"
  echo "$hits"
  exit 1
fi
echo "core hygiene: OK ($(find "$core" -name '*.?pp' | wc -l) files checked)"

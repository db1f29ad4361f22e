# Prints every line that builds a tokio runtime in product code: a
# `runtime::Builder`, `Runtime::new(` or `#[tokio::main]` outside a test
# module (`#[cfg(test)]` followed by `mod`, to the end of the file) and
# outside a file that is test-only as a whole (`#![cfg(test)]`,
# `#![cfg(feature = "testkit")]`, or `any` of the two).
FNR == 1 { skip = 0; pending = 0 }
/^[[:space:]]*#!\[cfg\((test|feature *= *"testkit"|any\((test|feature *= *"testkit"), *(test|feature *= *"testkit")\))\)\]/ { skip = 1 }
pending && /^[[:space:]]*(pub(\([a-z]+\))? +)?mod / { skip = 1 }
/^[[:space:]]*#\[/ { pending = pending || /^[[:space:]]*#\[cfg\(test\)\]/; next }
{ pending = 0 }
!skip && /runtime::Builder|Runtime::new\(|#\[tokio::main/ { print FILENAME ":" FNR ": " $0 }

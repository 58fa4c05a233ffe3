// The min/max decimation of cpdip's figures, re-implemented from its
// description (include/cpdip/io/decimate.hpp) for the tests to compare with:
// B equal time buckets over [t_first, t_last]; in each, the rows where any
// plotted column has its minimum or its maximum (the first on a tie); the
// first and the last row; a series of at most 2 B rows is kept whole.
// Returns the kept row indices, ascending.
export function decimate(t, columns, buckets) {
  const n = t.length;
  if (n <= 2 * buckets) return [...t.keys()];
  const keep = new Set([0, n - 1]);
  const t0 = t[0], span = t[n - 1] - t[0];
  const bucketOf = (i) => !(span > 0) ? 0 : Math.min(Math.floor(((t[i] - t0) / span) * buckets), buckets - 1);
  let begin = 0;
  while (begin < n) {
    const b = bucketOf(begin);
    let end = begin + 1;
    while (end < n && bucketOf(end) === b) end++;
    for (const c of columns) {
      let lo = begin, hi = begin;
      for (let i = begin + 1; i < end; i++) { if (c[i] < c[lo]) lo = i; if (c[i] > c[hi]) hi = i; }
      keep.add(lo); keep.add(hi);
    }
    begin = end;
  }
  return [...keep].sort((a, b) => a - b);
}

#pragma once
// The few LAPACK routines cpdip calls, declared for the Fortran interface of
// Debian's liblapack (gfortran: LOGICAL is int, character arguments take a
// hidden length at the end). Private to the library.

#include <cstddef>

extern "C" {
using LapackSelect2 = int (*)(const double* wr, const double* wi);
using LapackSelect3 = int (*)(const double* alphar, const double* alphai, const double* beta);

void dgees_(const char* jobvs, const char* sort, LapackSelect2 select, const int* n, double* a,
            const int* lda, int* sdim, double* wr, double* wi, double* vs, const int* ldvs,
            double* work, const int* lwork, int* bwork, int* info, std::size_t len_jobvs,
            std::size_t len_sort);

void dgges_(const char* jobvsl, const char* jobvsr, const char* sort, LapackSelect3 selctg,
            const int* n, double* a, const int* lda, double* b, const int* ldb, int* sdim,
            double* alphar, double* alphai, double* beta, double* vsl, const int* ldvsl,
            double* vsr, const int* ldvsr, double* work, const int* lwork, int* bwork, int* info,
            std::size_t len_jobvsl, std::size_t len_jobvsr, std::size_t len_sort);

void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi,
             double* scale, int* info, std::size_t len_job);

void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n,
             const double* a, const int* lda, const double* b, const int* ldb, double* c,
             const int* ldc, double* scale, int* info, std::size_t len_trana,
             std::size_t len_tranb);
}

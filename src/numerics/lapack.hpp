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

// the spectral computations of numerics/spectral.cpp
void dgeev_(const char* jobvl, const char* jobvr, const int* n, double* a, const int* lda,
            double* wr, double* wi, double* vl, const int* ldvl, double* vr, const int* ldvr,
            double* work, const int* lwork, int* info, std::size_t len_jobvl,
            std::size_t len_jobvr);

void dsyev_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w,
            double* work, const int* lwork, int* info, std::size_t len_jobz, std::size_t len_uplo);

void dgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, double* a,
             const int* lda, double* s, double* u, const int* ldu, double* vt, const int* ldvt,
             double* work, const int* lwork, int* info, std::size_t len_jobu,
             std::size_t len_jobvt);

// complex*16 arrays as interleaved (re, im) doubles, which std::complex<double> is
void zgesvd_(const char* jobu, const char* jobvt, const int* m, const int* n, void* a,
             const int* lda, double* s, void* u, const int* ldu, void* vt, const int* ldvt,
             void* work, const int* lwork, double* rwork, int* info, std::size_t len_jobu,
             std::size_t len_jobvt);

void dtrsyl_(const char* trana, const char* tranb, const int* isgn, const int* m, const int* n,
             const double* a, const int* lda, const double* b, const int* ldb, double* c,
             const int* ldc, double* scale, int* info, std::size_t len_trana,
             std::size_t len_tranb);
}

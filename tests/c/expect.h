/* Expected failures for the misuse tests: each counted, and printed when it does not happen as
 * expected (status and a fragment of the message). */
#ifndef MT_TEST_EXPECT_H
#define MT_TEST_EXPECT_H

#include <string.h>

#include "common.h"

static int checks, failures;

/* Checks `status` and that the last error contains `fragment`. */
static void expect(const char *call, mt_status status, mt_status expected, const char *fragment, int line) {
    ++checks;
    const char *message = last_error();
    if (status != expected || strstr(message, fragment) == NULL) {
        ++failures;
        printf("FAIL line %d: %s returned %u with \"%s\"; expected %u with \"%s\"\n", line, call,
               (unsigned)status, message, (unsigned)expected, fragment);
    }
}
#define EXPECT(call, status, fragment) expect(#call, (call), (status), (fragment), __LINE__)

static void expect_true(const char *what, int condition, int line) {
    ++checks;
    if (!condition) {
        ++failures;
        printf("FAIL line %d: %s\n", line, what);
    }
}
#define EXPECT_TRUE(condition) expect_true(#condition, (condition), __LINE__)

#endif

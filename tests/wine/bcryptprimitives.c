/* A stand-in for Windows' bcryptprimitives.dll, for the Wine tests only: Wine 8 does not ship it,
 * and Rust's standard library on Windows takes its random bytes (the HashMap seeds) from its
 * ProcessPrng. Windows 10 and 11 have the real one; nothing that ships loads this file.
 * It answers from RtlGenRandom (advapi32's SystemFunction036), which Wine has. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length)
{
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk))
            return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE; /* the real ProcessPrng never fails */
}

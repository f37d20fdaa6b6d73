# Version file of the cross libsodium wrapper (sodiumConfig.cmake): Debian bookworm's 1.0.18,
# accepted for any requested version since the API used (crypto_auth_hmacsha256) is stable.
set(PACKAGE_VERSION 1.0.18)
set(PACKAGE_VERSION_COMPATIBLE TRUE)

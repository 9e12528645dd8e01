# Sourced by scripts/drivers.sh and scripts/debian13.sh: the URI and keyring of the system's apt entry for a
# Debian suite, so that no archive host is written into the project.
# debian_source SUITE prints "URI KEYRING" (KEYRING "-" when the entry names none), or nothing.
debian_source() {
    local want="$1" f uri="" keyring=""
    # deb822 files first (the default since Debian 12), then the one-line sources.list format.
    for f in /etc/apt/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        read -r uri keyring < <(awk -v want="$want" '
            function flush() {
                if (!done && uris != "" && types ~ /(^| )deb( |$)/ && (" " suites " ") ~ (" " want " ")) {
                    split(uris, u, " "); print u[1], (signed == "" ? "-" : signed); done = 1
                }
                uris = ""; suites = ""; types = ""; signed = ""
            }
            /^[ \t]*$/ { flush(); next }
            /^[ \t]*#/ { next }
            { key = $1; sub(/:$/, "", key); $1 = ""; sub(/^ +/, "")
              if (key == "URIs") uris = $0; else if (key == "Suites") suites = $0
              else if (key == "Types") types = $0; else if (key == "Signed-By") signed = $0 }
            END { flush() }' "$f") || true
        [ -n "$uri" ] && break
    done
    if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
        # "deb [options] URI SUITE COMPONENTS...": the URI is the field before the suite.
        uri="$(awk -v want="$want" '$1 == "deb" { for (i = 2; i < NF; i++) if ($(i + 1) == want) { print $i; exit } }' \
            /etc/apt/sources.list)"
        keyring="-"
    fi
    [ -n "$uri" ] && echo "$uri ${keyring:--}"
    return 0
}

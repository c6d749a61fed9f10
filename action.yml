name: meshcheck
description: Validate meshes (STL, OBJ, PLY, OFF) and upload the findings as code-scanning alerts.
branding:
  icon: box
  color: blue
inputs:
  paths:
    description: Files or folders to check (space-separated).
    required: false
    default: "."
  args:
    description: Extra arguments for `meshcheck check` (e.g. --fail-on warning --baseline meshcheck-baseline.json).
    required: false
    default: ""
  version:
    description: meshcheck-cli version to install (empty for the latest release).
    required: false
    default: ""
  upload-sarif:
    description: Upload the SARIF report to GitHub code scanning.
    required: false
    default: "true"
runs:
  using: composite
  steps:
    - uses: actions/setup-python@v5
      with:
        python-version: "3.12"
    # Inputs reach the shell only through environment variables, split into words by `read`
    # (no globbing, no command substitution): a PR title or branch name fed to an input is
    # data, never code (GitHub's hardening guidance for `run:` scripts).
    - name: Install meshcheck
      shell: bash
      env:
        MESHCHECK_VERSION: ${{ inputs.version }}
      run: |
        if [ -n "$MESHCHECK_VERSION" ]; then spec="meshcheck-cli[fast]==$MESHCHECK_VERSION"; else spec="meshcheck-cli[fast]"; fi
        python -m pip install --quiet -- "$spec"
    - name: Run meshcheck
      id: run
      shell: bash
      env:
        MESHCHECK_PATHS: ${{ inputs.paths }}
        MESHCHECK_ARGS: ${{ inputs.args }}
      run: |
        set +e -f
        read -r -a paths <<< "$MESHCHECK_PATHS"
        read -r -a args <<< "$MESHCHECK_ARGS"
        meshcheck check "${args[@]}" --format sarif -o meshcheck.sarif -- "${paths[@]}"
        status=$?
        meshcheck check "${args[@]}" --format github -- "${paths[@]}" || true
        echo "status=$status" >> "$GITHUB_OUTPUT"
    - name: Upload SARIF
      if: ${{ inputs.upload-sarif == 'true' && always() }}
      uses: github/codeql-action/upload-sarif@v3
      with:
        sarif_file: meshcheck.sarif
        category: meshcheck
    - name: Fail on findings
      shell: bash
      env:
        MESHCHECK_STATUS: ${{ steps.run.outputs.status }}
      run: exit "${MESHCHECK_STATUS:-3}"

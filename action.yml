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
    - name: Install meshcheck
      shell: bash
      run: |
        if [ -n "${{ inputs.version }}" ]; then spec="meshcheck-cli==${{ inputs.version }}"; else spec="meshcheck-cli"; fi
        python -m pip install --quiet "$spec"
    - name: Run meshcheck
      id: run
      shell: bash
      run: |
        set +e
        meshcheck check ${{ inputs.paths }} ${{ inputs.args }} --format sarif -o meshcheck.sarif
        status=$?
        meshcheck check ${{ inputs.paths }} ${{ inputs.args }} --format github || true
        echo "status=$status" >> "$GITHUB_OUTPUT"
    - name: Upload SARIF
      if: ${{ inputs.upload-sarif == 'true' && always() }}
      uses: github/codeql-action/upload-sarif@v3
      with:
        sarif_file: meshcheck.sarif
        category: meshcheck
    - name: Fail on findings
      shell: bash
      run: exit ${{ steps.run.outputs.status }}

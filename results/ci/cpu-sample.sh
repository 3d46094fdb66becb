#!/bin/bash
# logs: epoch busy% over 10 s windows
read -r _ u n s i w q sq st _ < /proc/stat; pb=$((u+n+s+q+sq+st)); pt=$((pb+i+w))
while true; do sleep 10; read -r _ u n s i w q sq st _ < /proc/stat; b=$((u+n+s+q+sq+st)); t=$((b+i+w)); echo "$(date +%s) $(( 100*(b-pb)/(t-pt) ))"; pb=$b; pt=$t; done
